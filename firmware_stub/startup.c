/*
 * Cortex-M3 start-up without a vendor HAL: the vector table and the reset handler.
 *
 * The reset handler does what the C standard promises main(): it copies .data's initial values from flash to
 * SRAM and zeroes .bss (symbols from sections.ld), then calls main(). Every other exception traps in a loop
 * so a debugger can see which one fired (IPSR).  The table lists the 16 core entries only; the STM32F103's
 * peripheral interrupts are not used by this stub.
 */
#include <stdint.h>

extern uint32_t _sidata; /* start of .data's initial values in flash */
extern uint32_t _sdata;  /* start of .data in SRAM */
extern uint32_t _edata;
extern uint32_t _sbss;
extern uint32_t _ebss;
extern uint32_t _estack; /* top of SRAM: initial main stack pointer */

int main(void);
void Reset_Handler(void);
void Default_Handler(void);
void SysTick_Handler(void) __attribute__((weak, alias("Default_Handler")));
void NMI_Handler(void) __attribute__((weak, alias("Default_Handler")));
void HardFault_Handler(void) __attribute__((weak, alias("Default_Handler")));
void MemManage_Handler(void) __attribute__((weak, alias("Default_Handler")));
void BusFault_Handler(void) __attribute__((weak, alias("Default_Handler")));
void UsageFault_Handler(void) __attribute__((weak, alias("Default_Handler")));
void SVC_Handler(void) __attribute__((weak, alias("Default_Handler")));
void DebugMon_Handler(void) __attribute__((weak, alias("Default_Handler")));
void PendSV_Handler(void) __attribute__((weak, alias("Default_Handler")));

typedef void (*vector_t)(void);

/* Entry 0 is the initial stack pointer, not a handler: the cast through uintptr_t is the usual idiom. */
extern const vector_t vector_table[16];
__attribute__((section(".isr_vector"), used)) const vector_t vector_table[16] = {
    (vector_t)(uintptr_t)&_estack,
    Reset_Handler,
    NMI_Handler,
    HardFault_Handler,
    MemManage_Handler,
    BusFault_Handler,
    UsageFault_Handler,
    0, 0, 0, 0, /* reserved */
    SVC_Handler,
    DebugMon_Handler,
    0, /* reserved */
    PendSV_Handler,
    SysTick_Handler,
};

void Reset_Handler(void)
{
    /* the linker's section bounds are distinct objects: compare their addresses, not the pointers (C99 6.5.8p5) */
    const uint32_t *src = &_sidata;
    uint32_t *dst = &_sdata;
    while ((uintptr_t)dst < (uintptr_t)&_edata) {
        *dst = *src;
        ++dst;
        ++src;
    }
    dst = &_sbss;
    while ((uintptr_t)dst < (uintptr_t)&_ebss) {
        *dst = 0u;
        ++dst;
    }
    (void)main();
    for (;;) {
    }
}

void Default_Handler(void)
{
    for (;;) {
    }
}
