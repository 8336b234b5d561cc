"""The design of parr_ik_track: plain, frozen dataclasses that codegen.track produces and the templates (through
track_view) and the bit-exact model (fixedpoint.model) read, so neither needs the lowering that builds them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from parr_codegen.fixedpoint.kernel_info import KernelInfo
from parr_codegen.fixedpoint.ops import Op


@dataclass(frozen=True)
class TrackPlay:
    """One play of the inverse PI operator of one leg, in the length format."""

    width_q: int                # r'_j rounded
    weight_q: int               # w'_j in Q(shift)
    home_q: int                 # state word right after homing: d = z - v_home_q = -/+ width_q
    width: float                # exact (float64 reference) values
    weight: float
    home: float
    d_range: tuple[float, float]       # the state word d = z - v_prev: [-r', r'] (the invariant), mm
    state_range: tuple[float, float]   # proven range of the play's value z = v_prev + d, mm
    error: float                # proven |state - exact state| along any sequence, mm


@dataclass(frozen=True)
class TrackLeg:
    """Everything one channel's part of parr_ik_track needs: a leg's (length format, mm, offset PARR_L0) or the
    AD/AB servo's (branch "servo": angle format, degrees, no offset). Every "mm" below is the channel's unit."""

    branch: str
    y_lo_q: int                 # identified stroke range, inclusive, length format (rounded inwards)
    y_hi_q: int
    y_range: tuple[float, float]        # the same, mm, as identified
    kernel_ops: tuple[Op, ...]  # IR from the input op `yc` to the output c (empty when h is the identity)
    kernel_input: str
    kernel_output: str          # "" when c == 0
    kernels: tuple[KernelInfo, ...]
    gain_q: int                 # (gain' - 1) in Q(shift); 0 when it rounds to nothing
    slope_q: int                # gain_q + sum w_q: the factor of v when the plays are kept as d = z - v_prev
    gain: float                 # gain' (exact)
    shift: int
    v_home_q: int               # the previous v right after homing: P[0] rounded (plays start at z = v_home_q -/+ width_q)
    plays: tuple[TrackPlay, ...]
    v_range: tuple[float, float]
    v_error: float
    u_range: tuple[float, float]
    bound: float                # proven |len - exact| along any sequence, mm
    frac: int = 20              # the channel's fixed-point format: Q20 lengths, Q16 angles
    offset_q: int = 0           # added to the command: PARR_L0 for a leg (y = l - l0), 0 for the servo
    offset_error: float = 0.0   # |offset_q - exact offset|: l0's rounding for a leg
    unit: str = "mm"
    #: c = h^-1(y) - y when h is v + c0 (no kernel: c = -c0 rounded, every y); 0 otherwise
    c_const_q: int = 0

    @property
    def is_servo(self) -> bool:
        return self.branch == SERVO

    @property
    def micro_unit(self) -> str:
        """A millionth of the channel's unit, as bounds are stated: nm for a leg (mm), udeg for the servo (deg)."""
        return "nm" if self.unit == "mm" else "udeg"


#: the servo channel's branch name (inputs/servo.py SERVO)
SERVO = "servo"


@dataclass(frozen=True)
class TrackDesign:
    """parr_ik_track for one calibration: 'actuator' (two legs with state) or 'paper' (stateless dispatch)."""

    model: str
    legs: tuple[TrackLeg, ...]
    bound: float                # mm: the legs' commands
    #: the AD/AB servo's channel (actuator model with a [servo] table), None: *servo = gamma
    servo: TrackLeg | None = None

    @property
    def channels(self) -> tuple[TrackLeg, ...]:
        """The stateful channels in state order: l1, l2, then the servo when there is one."""
        return self.legs + ((self.servo,) if self.servo is not None else ())

    @property
    def n_plays(self) -> int:
        return sum(len(ch.plays) for ch in self.channels)

    @property
    def state_words(self) -> int:
        """int32 words of parr_track_t: each channel's previous v, then the plays (C99 has no empty struct: one
        unused word for a stateless model)."""
        return len(self.channels) + self.n_plays if self.legs else 1

    def first_slot(self, index: int) -> int:
        """The play index (in parr_track_t's play[]) of channel `index`'s first play."""
        return sum(len(ch.plays) for ch in self.channels[:index])

    @property
    def servo_bound_udeg(self) -> int:
        """The servo command's proven bound, micro-degrees (0 without a servo model: *servo = gamma exactly)."""
        return math.ceil(self.servo.bound * 1e6) if self.servo is not None else 0

    @property
    def bound_nm(self) -> int:
        return math.ceil(self.bound * 1e6)
