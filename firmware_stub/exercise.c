/*
 * Isokinetic DO/PL exercise (see exercise.h). Integer arithmetic only: the angle step per tick is split at
 * compile time into a whole part and a remainder that a Bresenham accumulator spreads over the ticks, so the
 * speed is exact on average and never drifts.
 */
#include "exercise.h"

#if PARR_LENGTH_FRAC_BITS > 23
#error "exercise_stroke_to_pulses() needs PARR_STEP_LENGTH * PARR_PULSES_PER_STEP < 2^31 (length format <= Q23)"
#endif

#define ANGLE_ONE ((int64_t)PARR_ANGLE_ONE)
#define MDEG_TO_ANGLE(mdeg) ((int32_t)(((int64_t)(mdeg) * ANGLE_ONE) / 1000))
#define EXERCISE_LOW MDEG_TO_ANGLE(EXERCISE_LOW_MDEG)
#define EXERCISE_HIGH MDEG_TO_ANGLE(EXERCISE_HIGH_MDEG)
/* angle per tick = EXERCISE_SPEED_MDEG_S * 2^F / (1000 * EXERCISE_TICK_HZ) = STEP_WHOLE + STEP_REM / STEP_DEN */
#define EXERCISE_STEP_NUM ((int64_t)EXERCISE_SPEED_MDEG_S * ANGLE_ONE)
#define EXERCISE_STEP_DEN ((int64_t)1000 * EXERCISE_TICK_HZ)
#define EXERCISE_STEP_DEN_U (1000u * (uint32_t)EXERCISE_TICK_HZ)
#define EXERCISE_STEP_WHOLE ((int32_t)(EXERCISE_STEP_NUM / EXERCISE_STEP_DEN))
#define EXERCISE_STEP_REM (EXERCISE_STEP_NUM % EXERCISE_STEP_DEN)

int32_t exercise_stroke_to_pulses(int32_t stroke)
{
    /* pulses = stroke * PULSES_PER_STEP / STEP_LENGTH, rounded half away from zero, without a 64-bit division:
     * stroke = whole * STEP_LENGTH + part with |part| < STEP_LENGTH, so part * PULSES_PER_STEP fits in int32.
     * The divisions are the core's 32-bit SDIV (2..12 cycles), once per tick and actuator. */
    const int32_t whole = stroke / PARR_STEP_LENGTH;
    const int32_t part = stroke % PARR_STEP_LENGTH;
    const int32_t half = PARR_STEP_LENGTH / 2;
    const int32_t frac = ((part * PARR_PULSES_PER_STEP) + ((part >= 0) ? half : -half)) / PARR_STEP_LENGTH;
    return (whole * PARR_PULSES_PER_STEP) + frac;
}

static int32_t clamp_pulses(int32_t p)
{
    int32_t r = p;
    if (p < 0) {
        r = 0;
    } else if (p > ACTUATOR_MAX_PULSES) {
        r = ACTUATOR_MAX_PULSES;
    } else {
        /* inside the stroke: unchanged */
    }
    return r;
}

static void command(exercise_t *ex)
{
    int32_t len[2];
    int i;
    ex->status = parr_ik_dopl(ex->alpha, len);
    if (ex->status == PARR_OUT_OF_RANGE) {
        ex->fault = 1; /* len untouched: freeze the set-points where they are */
    } else {
        if (ex->status == PARR_OUTSIDE_CALIBRATION) {
            ++ex->outside_calibration_ticks;
        }
        for (i = 0; i < 2; ++i) {
            ex->pulses[i] = clamp_pulses(ACTUATOR_HOME_PULSES + exercise_stroke_to_pulses(len[i] - PARR_L0));
        }
    }
}

void exercise_init(exercise_t *ex)
{
    /* start where the platform stands, at home (alpha = 0), and move towards the high end: starting at an end
     * would command a jump of the whole way there in one tick */
    ex->alpha = (EXERCISE_LOW > 0) ? EXERCISE_LOW : ((EXERCISE_HIGH < 0) ? EXERCISE_HIGH : 0);
    ex->direction = 1;
    ex->remainder = 0u;
    ex->pulses[0] = ACTUATOR_HOME_PULSES;
    ex->pulses[1] = ACTUATOR_HOME_PULSES;
    ex->outside_calibration_ticks = 0u;
    ex->neutral_crossings = 0u;
    ex->fault = 0;
    command(ex);
}

void exercise_tick(exercise_t *ex)
{
    int32_t step = EXERCISE_STEP_WHOLE;
    int32_t next;
    const int64_t rem = EXERCISE_STEP_REM; /* < EXERCISE_STEP_DEN */
    if (ex->fault == 0) {
        ex->remainder += (uint32_t)rem;
        if (ex->remainder >= EXERCISE_STEP_DEN_U) {
            ex->remainder -= EXERCISE_STEP_DEN_U;
            ++step;
        }
        next = ex->alpha + (ex->direction * step);
        if (next >= EXERCISE_HIGH) { /* reflect at the ends so the speed stays constant through the reversal */
            next = EXERCISE_HIGH - (next - EXERCISE_HIGH);
            ex->direction = -1;
        } else if (next <= EXERCISE_LOW) {
            next = EXERCISE_LOW + (EXERCISE_LOW - next);
            ex->direction = 1;
        } else {
            /* between the ends: keep going */
        }
        if ((next >= 0) != (ex->alpha >= 0)) {
            ++ex->neutral_crossings;
        }
        ex->alpha = next;
        command(ex);
    }
}
