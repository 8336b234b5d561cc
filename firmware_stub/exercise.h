/*
 * The isokinetic DO/PL exercise, free of hardware so the host can test it: the platform's alpha moves at a
 * constant angular speed between two angles, reversing at each end, and each 1 ms tick turns the calibrated
 * actuator lengths of parr_ik_dopl() into pulse set-points.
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
#ifndef EXERCISE_SPEED_MDEG_S
#define EXERCISE_SPEED_MDEG_S 10000  /* 10 deg/s */
#endif
#define EXERCISE_TICK_HZ 1000        /* control loop rate, SysTick */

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
    int32_t pulses[2];      /* last set-points of actuators 1 and 2, pulses from the retracted end */
    parr_status_t status;   /* status of the last parr_ik_dopl() call */
    uint32_t outside_calibration_ticks; /* ticks whose correction was held at a domain edge */
    uint32_t neutral_crossings;         /* alpha crossed 0: the paper's DO/PL pieces step there (docs/mathematics.md) */
    int32_t fault;          /* 1 after PARR_OUT_OF_RANGE: set-points are frozen */
} exercise_t;

void exercise_init(exercise_t *ex);
void exercise_tick(exercise_t *ex);
int32_t exercise_stroke_to_pulses(int32_t stroke);

#endif /* EXERCISE_H */
