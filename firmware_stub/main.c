/*
 * Firmware stub for the PARR controller (STM32F103ZET6, Cortex-M3, no FPU): a 1 kHz SysTick control loop
 * running the isokinetic DO/PL exercise of exercise.c through the generated parr_ik_dopl().
 *
 * No vendor HAL: the three SysTick registers are defined here (ARMv7-M ARM, B3.3). The core clock after reset
 * is the STM32's 8 MHz HSI; a board that switches to the 72 MHz PLL builds with -DCORE_CLOCK_HZ=72000000.
 * The pulse set-points land in g_exercise.pulses[]; a real board hands them to its motor-driver timers there.
 */
#include <stdint.h>

#include "exercise.h"

#ifndef CORE_CLOCK_HZ
#define CORE_CLOCK_HZ 8000000u
#endif

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u) /* control and status */
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u) /* reload value (24 bits) */
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u) /* current value */
#define SYST_CSR_ENABLE (1u << 0)
#define SYST_CSR_TICKINT (1u << 1)
#define SYST_CSR_CLKSOURCE_CPU (1u << 2)

#if (CORE_CLOCK_HZ / EXERCISE_TICK_HZ - 1u) > 0xFFFFFFu
#error "SysTick reload does not fit in 24 bits"
#endif

void SysTick_Handler(void);

static volatile uint32_t g_ticks;
extern exercise_t g_exercise;
exercise_t g_exercise; /* global so a debugger can watch the set-points */

void SysTick_Handler(void)
{
    ++g_ticks;
}

static void systick_start(void)
{
    SYST_RVR = (CORE_CLOCK_HZ / (uint32_t)EXERCISE_TICK_HZ) - 1u;
    SYST_CVR = 0u;
    SYST_CSR = SYST_CSR_ENABLE | SYST_CSR_TICKINT | SYST_CSR_CLKSOURCE_CPU;
}

int main(void)
{
    uint32_t done = 0u;
    exercise_init(&g_exercise);
    systick_start();
    for (;;) {
        while (g_ticks == done) {
            __asm__ volatile("wfi");
        }
        ++done;
        exercise_tick(&g_exercise);
    }
}
