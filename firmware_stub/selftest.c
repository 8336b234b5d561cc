/*
 * Self-test over ARM semihosting (see selftest.h): reports as text lines "WORD key=value ...", then exits.
 * No library calls: the numbers are formatted here, and each line goes out in one SYS_WRITE0 trap.
 */
#include "selftest.h"
#include "vectors.h"

#ifndef STUB_SELFTEST_TICKS
#error "selftest.c is built only with -DSTUB_SELFTEST_TICKS=N (make SELFTEST_TICKS=N)"
#endif

/* ARM semihosting operations (ARM IHI 0059) and the exit reason that carries a status (SYS_EXIT_EXTENDED). */
#define SYS_WRITE0 0x04u
#define SYS_EXIT_EXTENDED 0x20u
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u

#define EXIT_DONE 0u          /* the run completed */
#define EXIT_EXERCISE_FAULT 1u /* parr_ik_track returned PARR_OUT_OF_RANGE: set-points frozen */
#define EXIT_EXERCISE_STOPPED 2u /* parr_ik_track returned PARR_OUT_OF_REACH: the exercise holds its last command */
#define EXIT_EXCEPTION 3u     /* a fault exception (HardFault, ...) fired */
#define EXIT_TICK_BUDGET 4u   /* a tick's computation took more than SELFTEST_TICK_BUDGET_CYCLES */
/* The most core clock cycles a tick's computation may take: 10 % of a 1 kHz tick at 72 MHz. */
#define SELFTEST_TICK_BUDGET_CYCLES 7200u

/* SysTick and the System Control Block (ARMv7-M ARM, B3.2 and B3.3). */
#define SYST_CSR (*(volatile const uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile const uint32_t *)0xE000E014u)
#define SYST_CALIB (*(volatile const uint32_t *)0xE000E01Cu)
#define SCB_CFSR (*(volatile const uint32_t *)0xE000ED28u)
#define SCB_HFSR (*(volatile const uint32_t *)0xE000ED2Cu)

#define SELFTEST_PROBE_TICKS 8u /* SysTick periods the rate probe measures */
#define LINE_CHARS 200u
static const char k_digits[] = "0123456789abcdef";
#define SPIN_INSTRUCTIONS 4u /* instructions per iteration of spin_until_change's loop */

typedef struct {
    char text[LINE_CHARS];
    uint32_t n;
} line_t;

static uint32_t semihost(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

static void put_char(line_t *line, char c)
{
    if (line->n < (LINE_CHARS - 2u)) { /* room for the newline and the terminator */
        line->text[line->n] = c;
        ++line->n;
    }
}

static void put_text(line_t *line, const char *s)
{
    uint32_t i;
    for (i = 0u; s[i] != '\0'; ++i) {
        put_char(line, s[i]);
    }
}

static void put_unsigned(line_t *line, uint32_t v)
{
    char digits[10];
    uint32_t n = 0u;
    uint32_t rest = v;
    do {
        digits[n] = k_digits[rest % 10u];
        ++n;
        rest /= 10u;
    } while (rest != 0u);
    while (n > 0u) {
        --n;
        put_char(line, digits[n]);
    }
}

/* " key=value" with a signed decimal value. */
static void put_int(line_t *line, const char *key, int32_t v)
{
    put_char(line, ' ');
    put_text(line, key);
    put_char(line, '=');
    if (v < 0) {
        put_char(line, '-');
        put_unsigned(line, 0u - (uint32_t)v); /* |v|, also for INT32_MIN */
    } else {
        put_unsigned(line, (uint32_t)v);
    }
}

static void put_uint(line_t *line, const char *key, uint32_t v)
{
    put_char(line, ' ');
    put_text(line, key);
    put_char(line, '=');
    put_unsigned(line, v);
}

static void put_hex(line_t *line, const char *key, uint32_t v)
{
    uint32_t shift = 32u;
    put_char(line, ' ');
    put_text(line, key);
    put_text(line, "=0x");
    do {
        shift -= 4u;
        put_char(line, k_digits[(v >> shift) & 0xFu]);
    } while (shift != 0u);
}

static void begin_line(line_t *line, const char *word)
{
    line->n = 0u;
    put_text(line, word);
}

static void emit(line_t *line)
{
    line->text[line->n] = '\n';
    line->text[line->n + 1u] = '\0';
    (void)semihost(SYS_WRITE0, line->text);
}

static void finish(uint32_t status)
{
    const uint32_t block[2] = {ADP_STOPPED_APPLICATION_EXIT, status};
    (void)semihost(SYS_EXIT_EXTENDED, block);
    for (;;) { /* no debugger took the exit: stay here */
    }
}

/* Busy-wait until *ticks differs from seen; returns the loop's iterations, each SPIN_INSTRUCTIONS long. */
static uint32_t spin_until_change(const volatile uint32_t *ticks, uint32_t seen)
{
    uint32_t spins = 0u;
    uint32_t now;
    __asm__ volatile("1: ldr %1, [%2]\n\t"
                     "adds %0, %0, #1\n\t"
                     "cmp %1, %3\n\t"
                     "beq 1b"
                     : "+l"(spins), "=&l"(now)
                     : "l"(ticks), "l"(seen)
                     : "cc", "memory");
    return spins;
}

uint32_t selftest_begin(const volatile uint32_t *ticks, uint32_t core_clock_hz, uint32_t tick_hz)
{
    line_t line;
    uint32_t spins = 0u;
    uint32_t k;
    begin_line(&line, "SYSTICK");
    put_uint(&line, "core_clock_hz", core_clock_hz);
    put_uint(&line, "tick_hz", tick_hz);
    put_uint(&line, "rvr", SYST_RVR);
    put_hex(&line, "csr", SYST_CSR);
    put_hex(&line, "calib", SYST_CALIB);
    emit(&line);
    /* wait for a tick edge, then count the spins over SELFTEST_PROBE_TICKS whole periods */
    (void)spin_until_change(ticks, *ticks);
    for (k = 0u; k < SELFTEST_PROBE_TICKS; ++k) {
        spins += spin_until_change(ticks, *ticks);
    }
    begin_line(&line, "RATE");
    put_uint(&line, "ticks", SELFTEST_PROBE_TICKS);
    put_uint(&line, "spins", spins);
    put_uint(&line, "spin_instructions", SPIN_INSTRUCTIONS);
    emit(&line);
    return *ticks;
}

static void put_exercise(line_t *line, const exercise_t *ex)
{
    put_int(line, "alpha", ex->alpha);
    put_int(line, "l1", ex->len[0]);
    put_int(line, "l2", ex->len[1]);
    put_int(line, "p1", ex->pulses[0]);
    put_int(line, "p2", ex->pulses[1]);
}

void selftest_after_tick(const exercise_t *ex, uint32_t ticks_done, uint32_t ticks_now, uint32_t tick_cycles)
{
    static uint32_t start_tick = 0u; /* SysTick count when the control loop started */
    static uint32_t control_ticks = 0u;
    static uint32_t crossings = 0u;
    static uint32_t backlog_max = 0u;
    static uint32_t cycles_max = 0u;
    static uint32_t cycles_sum = 0u; /* < 2^32: STUB_SELFTEST_TICKS ticks of at most a period each */
    static exercise_t before; /* the state after the previous tick (the fields put_exercise prints) */
    line_t line;
    if (control_ticks == 0u) {
        start_tick = ticks_done - 1u;
    }
    ++control_ticks;
    cycles_sum += tick_cycles;
    if (tick_cycles > cycles_max) {
        cycles_max = tick_cycles;
    }
    if ((ticks_now - ticks_done) > backlog_max) {
        backlog_max = ticks_now - ticks_done; /* ticks that came while this one was being computed */
    }
    if (ex->neutral_crossings != crossings) {
        crossings = ex->neutral_crossings;
        begin_line(&line, "CROSS_FROM");
        put_uint(&line, "tick", control_ticks - 1u);
        put_exercise(&line, &before);
        emit(&line);
        begin_line(&line, "CROSS_TO");
        put_uint(&line, "tick", control_ticks);
        put_exercise(&line, ex);
        emit(&line);
    }
    before.alpha = ex->alpha; /* field by field: a struct copy may become a memcpy() call */
    before.len[0] = ex->len[0];
    before.len[1] = ex->len[1];
    before.pulses[0] = ex->pulses[0];
    before.pulses[1] = ex->pulses[1];
    if ((control_ticks >= (uint32_t)STUB_SELFTEST_TICKS) || (ex->fault != 0) || (ex->stopped != 0)) {
        begin_line(&line, "DONE");
        put_uint(&line, "control_ticks", control_ticks);
        put_uint(&line, "start_tick", start_tick);
        put_uint(&line, "systick_ticks", ticks_now);
        put_uint(&line, "backlog_max", backlog_max);
        emit(&line);
        begin_line(&line, "TICK");
        put_uint(&line, "cycles_max", cycles_max);
        put_uint(&line, "cycles_mean", cycles_sum / control_ticks);
        put_uint(&line, "budget", SELFTEST_TICK_BUDGET_CYCLES);
        emit(&line);
        begin_line(&line, "STATE");
        put_exercise(&line, ex);
        put_int(&line, "direction", ex->direction);
        put_uint(&line, "remainder", ex->remainder);
        put_int(&line, "status", (int32_t)ex->status);
        put_int(&line, "servo", ex->servo);
        put_uint(&line, "outside_calibration_ticks", ex->outside_calibration_ticks);
        put_uint(&line, "neutral_crossings", ex->neutral_crossings);
        put_int(&line, "fault", ex->fault);
        put_int(&line, "stopped", ex->stopped);
        emit(&line);
        begin_line(&line, "FEED");
        put_int(&line, "v1", ex->pulse_rate[0]);
        put_int(&line, "v2", ex->pulse_rate[1]);
        put_int(&line, "over_speed", ex->over_speed);
        emit(&line);
        if (ex->fault != 0) {
            finish(EXIT_EXERCISE_FAULT);
        } else if (ex->stopped != 0) {
            begin_line(&line, "HELD");
            put_uint(&line, "tick", control_ticks);
            put_exercise(&line, &before);
            emit(&line);
            finish(EXIT_EXERCISE_STOPPED);
        } else if (cycles_max > SELFTEST_TICK_BUDGET_CYCLES) {
            finish(EXIT_TICK_BUDGET);
        } else {
            finish(EXIT_DONE);
        }
    }
}

/* Every fault exception: report which one, where, and why (CFSR, HFSR), then exit with EXIT_EXCEPTION.
 * frame is the exception's stack frame on the main stack: r0-r3, r12, lr, pc, xPSR. */
void selftest_fault(const uint32_t *frame);
void selftest_fault(const uint32_t *frame)
{
    line_t line;
    uint32_t ipsr;
    __asm__ volatile("mrs %0, ipsr" : "=r"(ipsr));
    begin_line(&line, "FAULT");
    put_uint(&line, "exception", ipsr & 0x1FFu);
    put_hex(&line, "pc", frame[6]);
    put_hex(&line, "lr", frame[5]);
    put_hex(&line, "cfsr", SCB_CFSR);
    put_hex(&line, "hfsr", SCB_HFSR);
    emit(&line);
    finish(EXIT_EXCEPTION);
}

/* The handlers startup.c leaves weak: hand the main stack pointer (the frame) to selftest_fault. */
__attribute__((naked)) void HardFault_Handler(void)
{
    __asm__("mrs r0, msp\n\t"
            "b selftest_fault");
}
void NMI_Handler(void) __attribute__((alias("HardFault_Handler")));
void MemManage_Handler(void) __attribute__((alias("HardFault_Handler")));
void BusFault_Handler(void) __attribute__((alias("HardFault_Handler")));
void UsageFault_Handler(void) __attribute__((alias("HardFault_Handler")));
void SVC_Handler(void) __attribute__((alias("HardFault_Handler")));
void DebugMon_Handler(void) __attribute__((alias("HardFault_Handler")));
void PendSV_Handler(void) __attribute__((alias("HardFault_Handler")));
