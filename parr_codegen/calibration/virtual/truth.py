"""The simulated actuator with memory: lost motion that is taken up gradually after every reversal.

Why not the paper protocol's ActuatorModel: that one applies the whole dead band the moment a motion starts, which
is all a one-way experiment can see. Out-and-back passes and exercise cycles reverse mid-stroke, so the truth needs
a state. It is deliberately NOT a Prandtl-Ishlinskii operator (the model calibrate fits), so that the fit is tested
against physics it does not assume:

- the nut sits somewhere in the screw's lost motion of width B: s in [-B/2, +B/2], drive position x = u + s;
- moving the command by du in direction d, a fraction rate(g) of du is absorbed by the slack instead of moving the
  rod, where g in [0, 1] is the slack still to take up in that direction (g = 1 just after a reversal, 0 taken up):
      dg/du = -rate(g) / B,   rate(g) = 1 - exp(-g / kappa)
  so the rod barely moves at first (rate ~ 1) and then picks up smoothly: an exponential tail of several tenths of
  a millimetre, not a dead band with a sharp edge. With G(g) = kappa ln(exp(g / kappa) - 1) the law integrates in
  closed form, G(g_new) = G(g_old) - |du| / B, so a step of any size is exact and the model is rate-independent;
- the rod stroke reached is y = homing + (1 + gain) x + bow (x / 50)^2 + lead * sin(2 pi x / pitch): the gain error
  and bow of ActuatorModel plus the periodic lead error of a ball screw, which no polynomial h represents.
Homing approaches home from below by default: right after it the slack of an extending move is taken up
(s = -B/2, the last move was an extension). Homed from above (the limit switch approached retracting), the slack
of a retracting move is taken up instead (s = +B/2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parr_codegen.calibration.virtual.simulate import ActuatorModel

#: ball-screw pitch (mm) of the periodic lead error; the CAHB-10 family uses a few mm
LEAD_PITCH_MM = 4.0


def _g_after(g: float, distance: float, lost: float, kappa: float) -> float:
    """The slack left after moving `distance` >= 0 with slack g (closed form of dg/du = -rate(g)/B)."""
    if g <= 0.0 or distance <= 0.0:
        return g
    k = kappa
    big_g = k * (g / k + np.log(-np.expm1(-g / k)))      # G(g) = kappa ln(e^{g/kappa} - 1), stable
    big_g -= distance / lost
    return float(k * np.logaddexp(0.0, big_g / k))       # inverse: g = kappa ln(1 + e^{G/kappa})


def take_up_positions(u: np.ndarray, lost: float, kappa: float, home_from: str) -> np.ndarray:
    """x = u + s along a command sequence from homing: the take-up law of the module docstring, for a lost motion
    `lost` in the command's own unit (mm of a screw, degrees of a gear train)."""
    u = np.asarray(u, dtype=float)
    half = lost / 2
    direction = 1 if home_from == "below" else -1   # the homing move's direction: its slack is taken up
    s, prev = -direction * half, 0.0
    out = np.empty(u.size)
    for k, uk in enumerate(u):
        du = uk - prev
        if du != 0.0:
            d = 1 if du > 0 else -1
            g = (s * d + half) / lost                  # slack left in direction d, in [0, 1]
            g = _g_after(min(max(g, 0.0), 1.0), abs(du), lost, kappa)
            s = d * (lost * g - half)
        prev = uk
        out[k] = uk + s
    return out


@dataclass(frozen=True)
class TakeUpActuator:
    """One actuator of the bidirectional simulation (module docstring)."""

    homing_mm: float
    gain: float
    bow_mm: float
    backlash_mm: float        # B, the total lost motion
    kappa: float              # take-up shape: the tail spans a few kappa * B of command
    lead_mm: float            # amplitude of the periodic lead error
    home_from: str = "below"  # the direction of the move that ends the homing ("below": extending)

    @classmethod
    def from_model(cls, model: ActuatorModel, kappa: float, lead_mm: float, home_from: str = "below"
                   ) -> TakeUpActuator:
        return cls(model.homing_mm, model.gain, model.bow_mm, model.backlash_mm, kappa, lead_mm, home_from)

    def drive_positions(self, u: np.ndarray) -> np.ndarray:
        """x = u + s for a command sequence that starts right after homing (monotone between samples)."""
        return take_up_positions(u, self.backlash_mm, self.kappa, self.home_from)

    def rod(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        return (self.homing_mm + (1 + self.gain) * x + self.bow_mm * (x / 50.0) ** 2
                + self.lead_mm * np.sin(2 * np.pi * x / LEAD_PITCH_MM))

    def reached(self, u: np.ndarray) -> np.ndarray:
        """Rod strokes from home reached along a command sequence that starts right after homing."""
        return self.rod(self.drive_positions(u))

    def describe(self) -> str:
        return (f"homing {self.homing_mm:+.4f} mm, gain {self.gain:+.5f}, bow {self.bow_mm:+.4f} mm at 50 mm, "
                f"lost motion {self.backlash_mm:.4f} mm taken up with kappa {self.kappa:.3f}, lead error "
                f"{self.lead_mm:.4f} mm per {LEAD_PITCH_MM:g} mm")


def take_up_actuators(models: tuple[ActuatorModel, ActuatorModel], seed: int, home_from: str = "below"
                      ) -> tuple[TakeUpActuator, TakeUpActuator]:
    """The same two units as the paper protocol's, with a take-up shape and a lead error of their own (a stream of
    random numbers separate from make_robot's, so the paper protocol's files stay as they were), homed alike."""
    rng = np.random.default_rng([seed, 2])
    kappa, lead = float(rng.uniform(0.15, 0.3)), float(rng.uniform(0.005, 0.015))
    units = [TakeUpActuator.from_model(m, kappa * float(rng.uniform(0.85, 1.15)), lead * float(rng.uniform(0.8, 1.2)),
                                       home_from) for m in models]
    return units[0], units[1]
