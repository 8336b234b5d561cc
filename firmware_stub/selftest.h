/*
 * Self-test over ARM semihosting, for an emulator or a debugger (built in only with -DSTUB_SELFTEST_TICKS=N,
 * `make SELFTEST_TICKS=N`; the semihosting trap BKPT 0xAB faults on a board with no debugger attached).
 *
 * It measures the SysTick period against the instruction clock (a busy-wait of known length), then lets the
 * control loop run N ticks, reporting every crossing of neutral and the cycles each tick's computation takes,
 * and exits with a status: 0 when the run completed, 1 when the exercise faulted (PARR_OUT_OF_RANGE), 2 when it
 * stopped (PARR_OUT_OF_REACH, PARR_OVER_LIMIT), 3 on any fault exception (with its registers), 4 when a tick
 * took more than its budget.
 * The lines it prints are described in firmware_stub/README.md.
 */
#ifndef SELFTEST_H
#define SELFTEST_H

#include <stdint.h>

#include "exercise.h"

/* Report the SysTick set-up and measure its period over a few ticks by busy-waiting, before the exercise
 * starts; returns the value of ticks once the probe is over. */
uint32_t selftest_begin(const volatile uint32_t *ticks, uint32_t core_clock_hz, uint32_t tick_hz);

/* After each control tick (tick_cycles: the core clock cycles its computation took, SysTick-measured): report a
 * crossing of neutral; after STUB_SELFTEST_TICKS ticks, report and exit (status 4 when a tick took more than
 * 7200 cycles, 10 % of a 1 kHz tick at 72 MHz: SELFTEST_TICK_BUDGET_CYCLES in selftest.c). */
void selftest_after_tick(const exercise_t *ex, uint32_t ticks_done, uint32_t ticks_now, uint32_t tick_cycles);

#endif /* SELFTEST_H */
