/*
 * Self-test over ARM semihosting, for an emulator or a debugger (built in only with -DSTUB_SELFTEST_TICKS=N,
 * `make SELFTEST_TICKS=N`; the semihosting trap BKPT 0xAB faults on a board with no debugger attached).
 *
 * It measures the SysTick period against the instruction clock (a busy-wait of known length), then lets the
 * control loop run N ticks, reporting every crossing of neutral, and exits with a status: 0 when the run
 * completed, 1 when the exercise faulted (PARR_OUT_OF_RANGE), 3 on any fault exception (with its registers).
 * The lines it prints are described in firmware_stub/README.md.
 */
#ifndef SELFTEST_H
#define SELFTEST_H

#include <stdint.h>

#include "exercise.h"

/* Report the SysTick set-up and measure its period over a few ticks by busy-waiting, before the exercise
 * starts; returns the value of ticks once the probe is over. */
uint32_t selftest_begin(const volatile uint32_t *ticks, uint32_t core_clock_hz, uint32_t tick_hz);

/* After each control tick: report a crossing of neutral; after STUB_SELFTEST_TICKS ticks, report and exit. */
void selftest_after_tick(const exercise_t *ex, uint32_t ticks_done, uint32_t ticks_now);

#endif /* SELFTEST_H */
