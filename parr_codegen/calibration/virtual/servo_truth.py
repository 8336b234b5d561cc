"""The simulated AD/AB servo: the platform's gamma reached against the servo command, through a gear train.

Why a truth of its own: the paper takes gamma to be the servo's rotation, but the servo's gear train loses motion
at every reversal and its ratio is off by a little, as the legs' screws do. Like the legs' truth (truth.py) it is
deliberately NOT a Prandtl-Ishlinskii operator, so that the servo's fitted model is tested against physics it does
not assume:

- lost motion: the gear train's backlash B (a few tenths of a degree) taken up gradually after every reversal
  (tooth flank compliance), by truth.py's take-up law (take_up_positions) in degrees: drive angle x = u + s;
- gamma = (1 + gain) x + bow (x / 36)^2: a gain error of 1-3 % (a gear ratio, a potentiometer's scale) and a small
  bow (the feedback potentiometer's non-linearity), in degrees at the MAW's 36 deg;
- no offset at home: gamma = 0 is defined as where the homed servo holds the platform (the gamma encoder is zeroed
  there), so the passes the servo takes no part in (it stays homed) read gamma = 0 exactly, as before.
It homes like the legs (`--home`): from below, the last homing move turned gamma up, so the slack of an
increasing move is taken up.

Its numbers come from a random stream of their own ([seed, SERVO_STREAM]), so that the robot's geometry, the legs
and their noise (and every existing file's numbers where the servo plays no part) stay as they were.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parr_codegen.calibration.virtual.truth import take_up_positions

#: the random stream of the servo's parameters (make_robot uses seed, truth.py [seed, 2], the runs' noise 1 and 3)
SERVO_STREAM = 4
#: the angle (deg) at which the bow is stated: the MAW of gamma
BOW_AT_DEG = 36.0


@dataclass(frozen=True)
class ServoGear:
    """The simulated servo (module docstring); every angle in degrees from home."""

    gain: float
    bow_deg: float            # extra gamma at |x| = BOW_AT_DEG, growing with x^2
    lost_deg: float           # B, the gear train's total lost motion
    kappa: float              # take-up shape, as truth.py's
    home_from: str = "below"

    def reached(self, u: np.ndarray) -> np.ndarray:
        """gamma reached along a servo command sequence that starts right after homing."""
        x = take_up_positions(np.asarray(u, dtype=float), self.lost_deg, self.kappa, self.home_from)
        x = x + (self.lost_deg / 2 if self.home_from == "below" else -self.lost_deg / 2)   # 0 at home (docstring)
        return (1 + self.gain) * x + self.bow_deg * (x / BOW_AT_DEG) ** 2

    def describe(self) -> str:
        return (f"gain {self.gain:+.5f}, bow {self.bow_deg:+.4f} deg at {BOW_AT_DEG:g} deg, lost motion "
                f"{self.lost_deg:.4f} deg taken up with kappa {self.kappa:.3f}")


def servo_gear(seed: int, home_from: str = "below") -> ServoGear:
    """The servo of the simulated robot of this seed."""
    rng = np.random.default_rng([seed, SERVO_STREAM])
    gain = float(rng.choice([-1, 1]) * rng.uniform(0.01, 0.03))
    bow, lost, kappa = float(rng.uniform(-0.05, 0.05)), float(rng.uniform(0.2, 0.5)), float(rng.uniform(0.15, 0.3))
    return ServoGear(gain, bow, lost, kappa, home_from)
