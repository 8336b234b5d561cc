/*
 * The isokinetic DO/PL exercise, free of hardware so the host can test it: the platform's alpha moves at a
 * constant angular speed between two angles, reversing at each end, and each 1 ms tick turns the calibrated
 * actuator lengths of parr_ik_track() (the pose alpha, beta = 0, gamma = EXERCISE_GAMMA_MDEG, 0 by default) into
 * pulse set-points. parr_ik_track is the generated entry point for every calibration: with an actuator model it
 * accounts for the direction each leg has travelled (its state lives in the exercise), with the paper's model it
 * gives parr_ik_dopl() at gamma = 0.
 *
 * When a pose needs a leg beyond the actuators' reach (PARR_OUT_OF_REACH) the exercise stops and holds the last
 * command: the set-points, the lengths and the tracking state stay as the last accepted tick left them. That is
 * not a fault (the command was refused before it was sent); PARR_OUT_OF_RANGE, an angle outside the MAW, is.
 *
 * Velocity feedforward: each tick also asks parr_ik_rates() for the legs' speeds at the pose and the exercise's
 * angular rate (the geometry's derivative, uncalibrated: the calibration's correction moves the set-points by
 * a fraction of a percent of that), and hands a driver in velocity mode each leg's speed in pulses per second.
 * A speed beyond the actuators' limit (PARR_OVER_LIMIT: the exercise is set faster than its legs can follow) stops
 * the exercise like PARR_OUT_OF_REACH, before the tick's command is sent.
 */
#ifndef EXERCISE_H
#define EXERCISE_H

#include <stdint.h>

#include "parr_kinematics.h"

/* Exercise parameters: millidegrees and millidegrees per second (integers, converted at compile time). */
#ifndef EXERCISE_LOW_MDEG
#define EXERCISE_LOW_MDEG (-10000)   /* plantarflexion end, -10 deg (inside the PL calibration domain) */
#endif
#ifndef EXERCISE_HIGH_MDEG
#define EXERCISE_HIGH_MDEG 12000     /* dorsiflexion end, +12 deg (inside the DO calibration domain) */
#endif
#ifndef EXERCISE_GAMMA_MDEG
#define EXERCISE_GAMMA_MDEG 0        /* AD/AB angle held during the exercise (the platform already stands there) */
#endif
#ifndef EXERCISE_SPEED_MDEG_S
#define EXERCISE_SPEED_MDEG_S 10000  /* 10 deg/s */
#endif
#define EXERCISE_TICK_HZ 1000u       /* control loop rate, SysTick */

/* Where the actuator stands at the home pose, in pulses from its retracted end. FIRMWARE ASSUMPTION: mid-stroke;
 * set it from your mechanism's homing. */
#ifndef ACTUATOR_HOME_PULSES
#define ACTUATOR_HOME_PULSES (ACTUATOR_MAX_PULSES / 2)
#endif
/* The full stroke in pulses: PARR_STROKE_LENGTH / PARR_STEP_LENGTH steps of PARR_PULSES_PER_STEP pulses. */
#define ACTUATOR_MAX_PULSES ((int32_t)((PARR_STROKE_LENGTH / PARR_STEP_LENGTH) * PARR_PULSES_PER_STEP))

typedef struct {
    int32_t alpha;          /* current angle, degrees * 2^PARR_ANGLE_FRAC_BITS */
    int32_t direction;      /* +1 towards EXERCISE_HIGH, -1 towards EXERCISE_LOW */
    uint32_t remainder;     /* fractional angle accumulated between ticks (Bresenham), 0 .. EXERCISE_STEP_DEN-1 */
    int32_t len[2];         /* last commanded whole leg lengths l1, l2 (parr_ik_track's len, length format) */
    int32_t servo;          /* last AD/AB servo command (parr_ik_track's *servo, angle format) */
    int32_t pulses[2];      /* last set-points of actuators 1 and 2, pulses from the retracted end */
    parr_status_t status;   /* status of the last parr_ik_track() call */
    uint32_t outside_calibration_ticks; /* ticks whose correction was held at a domain edge */
    uint32_t neutral_crossings;         /* alpha crossed 0: the paper's DO/PL pieces step there (docs/mathematics.md) */
    int32_t fault;          /* 1 after PARR_OUT_OF_RANGE: set-points are frozen */
    int32_t stopped;        /* 1 after PARR_OUT_OF_REACH (or PARR_OVER_LIMIT): stopped, holding the last command */
    int32_t speed[2];       /* the legs' feedforward speeds, mm/s * 2^PARR_SPEED_FRAC_BITS (parr_ik_rates' rate) */
    int32_t pulse_rate[2];  /* the same in pulses per second, the velocity-mode drivers' feedforward */
    int32_t over_speed;     /* 1 after PARR_OVER_LIMIT: the exercise's speed needs a leg beyond PARR_MAX_SPEED */
    parr_track_t track;     /* parr_ik_track's state: initialised once, at home, then only parr_ik_track writes it */
} exercise_t;

/* Start at home (call it once, right after homing: it initialises the tracking state there). */
void exercise_init(exercise_t *ex);
void exercise_tick(exercise_t *ex);
int32_t exercise_stroke_to_pulses(int32_t stroke);

#endif /* EXERCISE_H */
