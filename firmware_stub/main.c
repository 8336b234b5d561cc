/*
 * Firmware stub for the PARR controller (STM32F1, Cortex-M3, no FPU): a 1 kHz SysTick control loop running the
 * isokinetic DO/PL exercise of exercise.c through the generated parr_ik_track().
 *
 * No vendor HAL: the three SysTick registers are defined here (ARMv7-M ARM, B3.3), and nothing else of the chip
 * is touched. The core clock after reset is the STM32's 8 MHz HSI; a board that switches to the PLL builds with
 * DEFS=CORE_CLOCK_HZ=72000000u (QEMU's STM32VLDISCOVERY model runs its core at 24 MHz: `make qemu`).
 * The pulse set-points land in g_exercise.pulses[]; a real board hands them to its motor-driver timers there.
 * Built with -DSTUB_SELFTEST_TICKS=N, it runs N ticks and reports over semihosting (selftest.h).
 */
#include <stdint.h>

#include "exercise.h"
#include "vectors.h"
#ifdef STUB_SELFTEST_TICKS
#include "selftest.h"
#endif

#ifndef CORE_CLOCK_HZ
#define CORE_CLOCK_HZ 8000000u
#endif

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u) /* control and status */
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u) /* reload value (24 bits) */
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u) /* current value */
#define SYST_CSR_ENABLE (1u << 0)
#define SYST_CSR_TICKINT (1u << 1)
#define SYST_CSR_CLKSOURCE_CPU (1u << 2)

#if ((CORE_CLOCK_HZ) % EXERCISE_TICK_HZ) != 0u
#error "CORE_CLOCK_HZ is not a whole number of control ticks: the loop would not run at EXERCISE_TICK_HZ"
#endif
#if ((CORE_CLOCK_HZ) / EXERCISE_TICK_HZ - 1u) > 0xFFFFFFu
#error "SysTick reload does not fit in 24 bits"
#endif

extern exercise_t g_exercise;
static volatile uint32_t g_ticks;
exercise_t g_exercise; /* global so a debugger can watch the set-points */

void SysTick_Handler(void)
{
    ++g_ticks;
}

static void systick_start(void)
{
    SYST_RVR = ((uint32_t)(CORE_CLOCK_HZ) / EXERCISE_TICK_HZ) - 1u;
    SYST_CVR = 0u;
    SYST_CSR = SYST_CSR_ENABLE | SYST_CSR_TICKINT | SYST_CSR_CLKSOURCE_CPU;
}

int main(void)
{
    uint32_t done = 0u;
    exercise_init(&g_exercise);
    systick_start();
#ifdef STUB_SELFTEST_TICKS
    done = selftest_begin(&g_ticks, (uint32_t)(CORE_CLOCK_HZ), EXERCISE_TICK_HZ);
#endif
    for (;;) {
        while (g_ticks == done) {
            __asm__ volatile("wfi");
        }
        ++done;
#ifdef STUB_SELFTEST_TICKS
        {
            /* the core clock cycles the tick's computation takes: SysTick counts them down (CLKSOURCE = CPU) */
            const uint32_t before = SYST_CVR;
            uint32_t after;
            exercise_tick(&g_exercise);
            after = SYST_CVR;
            selftest_after_tick(&g_exercise, done, g_ticks,
                                (before >= after) ? (before - after) : (before + SYST_RVR + 1u - after));
        }
#else
        exercise_tick(&g_exercise);
#endif
    }
}
