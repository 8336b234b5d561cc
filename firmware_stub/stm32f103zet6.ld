/* STM32F103ZET6 (docs/mathematics.md): 512 KiB flash at 0x08000000, 64 KiB SRAM at 0x20000000. */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 512K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 64K
}
INCLUDE sections.ld
