/* STM32VLDISCOVERY board: STM32F100RB, 128 KiB flash at 0x08000000, 8 KiB SRAM at 0x20000000 (RM0041).
 * Also the memory map of QEMU's -M stm32vldiscovery, which the firmware tests boot. */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 128K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 8K
}
INCLUDE sections.ld
