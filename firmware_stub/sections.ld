/*
 * Section placement shared by every Cortex-M3 image of this project; the including script defines
 * MEMORY { FLASH, RAM }.  .data is loaded in FLASH and copied to RAM by Reset_Handler (startup.c).
 */
ENTRY(Reset_Handler)

SECTIONS
{
    .isr_vector : ALIGN(4)
    {
        KEEP(*(.isr_vector))
    } > FLASH

    .text : ALIGN(4)
    {
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    /* exception-unwinding tables of libgcc/newlib, if any are pulled in */
    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

    _sidata = LOADADDR(.data);
    .data : ALIGN(4)
    {
        _sdata = .;
        *(.data .data.*)
        . = ALIGN(4);
        _edata = .;
    } > RAM AT > FLASH

    .bss (NOLOAD) : ALIGN(4)
    {
        _sbss = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(4);
        _ebss = .;
    } > RAM

    /* The main stack grows down from the top of RAM. At least _stack_reserve bytes (default 1 KiB; the stub needs
     * about 100, -fstack-usage lists each function) must stay free above .bss, or the link fails here rather than
     * the board at run time. Another reserve: -Wl,--defsym=_stack_reserve=N. */
    _estack = ORIGIN(RAM) + LENGTH(RAM);
    _stack_reserve = DEFINED(_stack_reserve) ? _stack_reserve : 0x400;
    ASSERT(_ebss + _stack_reserve <= _estack, "RAM overflow: .data + .bss + _stack_reserve do not fit in RAM")
}
