/*
 * Cortex-M3 start-up without a vendor HAL: the vector table and the reset handler.
 *
 * The reset handler does what the C standard promises main(): it copies .data's initial values from flash to
 * SRAM and zeroes .bss (symbols from sections.ld), then calls main(). It calls no library function at any
 * optimisation level: the stores go through volatile pointers, so no compiler may merge the loops into
 * memcpy()/memset() calls (GCC does at -O2 otherwise, and newlib's would then run before .data exists).
 * Every other exception traps in a loop so a debugger can see which one fired (IPSR). The table lists the 16
 * core entries only; the STM32F1's peripheral interrupts are not used by this stub.
 */
#include <stddef.h>
#include <stdint.h>

#include "vectors.h"

/* Linker symbols: addresses only, word-aligned by sections.ld. Arrays, so indexing them is well-formed C. */
extern const uint32_t _sidata[]; /* .data's initial values in flash */
extern uint32_t _sdata[];        /* .data in SRAM, up to _edata */
extern uint32_t _edata[];
extern uint32_t _sbss[];         /* .bss in SRAM, up to _ebss */
extern uint32_t _ebss[];
extern uint32_t _estack[];       /* top of SRAM: the initial main stack pointer */

int main(void);
void SysTick_Handler(void) __attribute__((weak, alias("Default_Handler")));
void NMI_Handler(void) __attribute__((weak, alias("Default_Handler")));
void HardFault_Handler(void) __attribute__((weak, alias("Default_Handler")));
void MemManage_Handler(void) __attribute__((weak, alias("Default_Handler")));
void BusFault_Handler(void) __attribute__((weak, alias("Default_Handler")));
void UsageFault_Handler(void) __attribute__((weak, alias("Default_Handler")));
void SVC_Handler(void) __attribute__((weak, alias("Default_Handler")));
void DebugMon_Handler(void) __attribute__((weak, alias("Default_Handler")));
void PendSV_Handler(void) __attribute__((weak, alias("Default_Handler")));

/* Entry 0 is the initial stack pointer, not a handler: the cast through uintptr_t is the usual idiom. */
__attribute__((section(".isr_vector"), used)) const vector_t vector_table[16] = {
    (vector_t)(uintptr_t)_estack,
    Reset_Handler,
    NMI_Handler,
    HardFault_Handler,
    MemManage_Handler,
    BusFault_Handler,
    UsageFault_Handler,
    NULL, NULL, NULL, NULL, /* reserved */
    SVC_Handler,
    DebugMon_Handler,
    NULL, /* reserved */
    PendSV_Handler,
    SysTick_Handler,
};

/* Number of 32-bit words between two linker symbols (sections.ld aligns both ends to 4). */
static uint32_t words_between(const uint32_t *start, const uint32_t *end)
{
    return (uint32_t)(((uintptr_t)end - (uintptr_t)start) / 4u);
}

void Reset_Handler(void)
{
    volatile uint32_t *const data = _sdata;
    volatile uint32_t *const bss = _sbss;
    const uint32_t n_data = words_between(_sdata, _edata);
    const uint32_t n_bss = words_between(_sbss, _ebss);
    uint32_t i;
    for (i = 0u; i < n_data; ++i) {
        data[i] = _sidata[i];
    }
    for (i = 0u; i < n_bss; ++i) {
        bss[i] = 0u;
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
