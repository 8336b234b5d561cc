/*
 * Isokinetic DO/PL exercise (see exercise.h). Integer arithmetic only: the angle step per tick is split at
 * compile time into a whole part and a remainder that a Bresenham accumulator spreads over the ticks, so the
 * speed is exact on average and never drifts.
 */
#include "exercise.h"

#if PARR_LENGTH_FRAC_BITS > 23
#error "exercise_stroke_to_pulses() needs PARR_STEP_LENGTH * PARR_PULSES_PER_STEP < 2^31 (length format <= Q23)"
#endif

#define ANGLE_ONE_U ((uint64_t)PARR_ANGLE_ONE)
#define MDEG_TO_ANGLE(mdeg) ((int32_t)(((int64_t)(mdeg) * (int64_t)PARR_ANGLE_ONE) / 1000))
#define EXERCISE_LOW MDEG_TO_ANGLE(EXERCISE_LOW_MDEG)
#define EXERCISE_HIGH MDEG_TO_ANGLE(EXERCISE_HIGH_MDEG)
#define EXERCISE_GAMMA MDEG_TO_ANGLE(EXERCISE_GAMMA_MDEG)
/* the exercise's angular rate in parr_ik_rates' rate format, deg/s * 2^PARR_RATE_FRAC_BITS (speed > 0) */
#define EXERCISE_RATE_U (((uint64_t)EXERCISE_SPEED_MDEG_S * ((uint64_t)1u << PARR_RATE_FRAC_BITS)) / 1000u)
#if ((EXERCISE_SPEED_MDEG_S) <= 0) || ((EXERCISE_SPEED_MDEG_S) * (1 << PARR_RATE_FRAC_BITS) / 1000 > PARR_MAX_RATE)
#error "EXERCISE_SPEED_MDEG_S must be positive and within the robot file's max_rate_deg_s (PARR_MAX_RATE)"
#endif
/* a leg speed in the speed format is this many times the same speed in the length format per second */
#if PARR_SPEED_FRAC_BITS >= PARR_LENGTH_FRAC_BITS
#define SPEED_PER_LENGTH_U (1u << ((uint32_t)PARR_SPEED_FRAC_BITS - (uint32_t)PARR_LENGTH_FRAC_BITS))
#else
#error "the speed format is coarser than the length format: the feedforward would need a left shift"
#endif
/* angle per tick = EXERCISE_SPEED_MDEG_S * 2^F / (1000 * EXERCISE_TICK_HZ) = whole + rem / den (speed > 0) */
#define EXERCISE_STEP_NUM ((uint64_t)EXERCISE_SPEED_MDEG_S * ANGLE_ONE_U)
#define EXERCISE_STEP_DEN ((uint64_t)1000u * (uint64_t)EXERCISE_TICK_HZ)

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
    int32_t out = p;
    if (p < 0) {
        out = 0;
    } else if (p > ACTUATOR_MAX_PULSES) {
        out = ACTUATOR_MAX_PULSES;
    } else {
        /* inside the stroke: as it is */
    }
    return out;
}

/* The legs' speeds at the pose for the exercise's angular rate: PARR_OK, or the status that stops the exercise
 * (PARR_OVER_LIMIT: a leg would pass the actuators' speed; PARR_OUT_OF_REACH, PARR_OUT_OF_RANGE as parr_ik's). */
static parr_status_t feedforward(const exercise_t *ex, int32_t speed[2])
{
    static const uint64_t k_rate = EXERCISE_RATE_U; /* < PARR_MAX_RATE (checked above) */
    int32_t geometric[2]; /* parr_ik's lengths at the pose: the command is parr_ik_track's, not these */
    return parr_ik_rates(ex->alpha, 0, EXERCISE_GAMMA, ex->direction * (int32_t)k_rate, 0, 0, geometric, speed);
}

static void command(exercise_t *ex)
{
    static const uint32_t k_speed_per_length = SPEED_PER_LENGTH_U;
    int32_t len[2];
    int32_t servo;
    int32_t speed[2];
    uint32_t i;
    const parr_status_t rates = feedforward(ex, speed);
    if (rates == PARR_OUT_OF_RANGE) {
        ex->status = rates;
        ex->fault = 1; /* an angle outside the MAW: freeze the set-points where they are */
    } else if (rates != PARR_OK) {
        ex->status = rates;
        if (rates == PARR_OVER_LIMIT) {
            ex->over_speed = 1;
        }
        ex->stopped = 1; /* nothing sent this tick: stop, holding the last command */
    } else {
        ex->status = parr_ik_track(&ex->track, ex->alpha, 0, EXERCISE_GAMMA, len, &servo);
        if (ex->status == PARR_OUT_OF_RANGE) {
            ex->fault = 1; /* len and the state untouched: freeze the set-points where they are */
        } else if (ex->status == PARR_OUT_OF_REACH) {
            ex->stopped = 1; /* len and the state untouched: stop, holding the last command that was sent */
        } else {
            if (ex->status == PARR_OUTSIDE_CALIBRATION) {
                ++ex->outside_calibration_ticks;
            }
            ex->servo = servo; /* the servo's set-point: the calibrated AD/AB command (gamma without a servo model) */
            for (i = 0u; i < 2u; ++i) {
                ex->len[i] = len[i];
                ex->pulses[i] = clamp_pulses(ACTUATOR_HOME_PULSES + exercise_stroke_to_pulses(len[i] - PARR_L0));
                ex->speed[i] = speed[i];
                /* pulses/s: the speed in the length format per second (towards zero), as a stroke is turned */
                ex->pulse_rate[i] = exercise_stroke_to_pulses(speed[i] / (int32_t)k_speed_per_length);
            }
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
    ex->len[0] = PARR_L0;
    ex->len[1] = PARR_L0;
    ex->servo = EXERCISE_GAMMA;
    ex->pulses[0] = ACTUATOR_HOME_PULSES;
    ex->pulses[1] = ACTUATOR_HOME_PULSES;
    ex->outside_calibration_ticks = 0u;
    ex->neutral_crossings = 0u;
    ex->fault = 0;
    ex->stopped = 0;
    ex->speed[0] = 0;
    ex->speed[1] = 0;
    ex->pulse_rate[0] = 0;
    ex->pulse_rate[1] = 0;
    ex->over_speed = 0;
    parr_track_init(&ex->track); /* the platform stands at home: the state right after homing */
    command(ex);
}

void exercise_tick(exercise_t *ex)
{
    static const uint64_t k_step_whole = EXERCISE_STEP_NUM / EXERCISE_STEP_DEN;
    static const uint64_t k_step_rem = EXERCISE_STEP_NUM % EXERCISE_STEP_DEN;
    static const uint64_t k_step_den = EXERCISE_STEP_DEN;
    int32_t step = (int32_t)k_step_whole;
    int32_t next;
    if ((ex->fault == 0) && (ex->stopped == 0)) {
        ex->remainder += (uint32_t)k_step_rem;
        if (ex->remainder >= (uint32_t)k_step_den) {
            ex->remainder -= (uint32_t)k_step_den;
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
