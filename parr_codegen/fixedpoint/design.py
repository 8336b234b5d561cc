"""The lowered design: plain, frozen dataclasses that the lowering produces and everything after it reads.

The C templates (through codegen.render) and the bit-exact Python model (fixedpoint.model) consume the same
design, so they cannot disagree; neither imports the lowering that builds it. The design holds everything the
templates need (the inputs' identity, every header constant already quantised and proven to fit int32_t, and
the exact kinematics the float baselines print), so rendering reads the design and nothing else.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import sympy as sp

from parr_codegen.api import Function
from parr_codegen.fixedpoint.rates_design import RatesDesign
from parr_codegen.fixedpoint.ops import Op
from parr_codegen.fixedpoint.piece import Piece, ReachCheck  # noqa: F401  (re-exported: read with the design)
from parr_codegen.fixedpoint.track_design import TrackDesign


@dataclass(frozen=True)
class FunctionIR:
    """One API function as lowered: its entry in the API and its pieces."""

    api: Function
    pieces: tuple[Piece, ...]         # ordered by lo_q; cover the MAW of the (single) selector argument
    bound: float                      # mm

    @property
    def name(self) -> str:
        return self.api.name

    @property
    def args(self) -> tuple[str, ...]:
        """The angle arguments (axis names), in argument order."""
        return self.api.angles

    @property
    def selector(self) -> str:
        return self.args[0]


def rates_function(jd: RatesDesign) -> FunctionIR:
    """A rates-family function as the evidence sees a function (box partition, bound composition): its one piece
    over the MAW, the reach tests included; its bound is of jd.bounded, not of the piece's lengths."""
    return FunctionIR(jd.api, (jd.piece,), jd.bound)


@dataclass(frozen=True)
class Inputs:
    """Which inputs the design comes from: names and contents, for the banner and the generation id."""

    robot_name: str
    robot_sha256: str
    calibration_name: str
    calibration_sha256: str
    calibration_id: int                    # CRC-32 of the calibration's content (Calibration.content_id)


@dataclass(frozen=True)
class Domain:
    """A motion's calibration domain: as given (degrees) and as the pieces test it (angle format, inclusive)."""

    motion: str
    lo_deg: float
    hi_deg: float
    lo_q: int                              # rounded inwards: the inputs that count as inside it
    hi_q: int
    assumed: bool                          # the paper gives no domain: the file assumes one


@dataclass(frozen=True)
class Actuator:
    """The actuator constants of the header, in the robot file's units and in the length format."""

    pulses_per_step: int
    mm_per_step: float
    stroke_mm: float
    step_q: int
    stroke_q: int


@dataclass(frozen=True)
class Correction:
    """One calibration polynomial as the float baselines evaluate it: dl(theta), theta in degrees."""

    motion: str
    branch: str
    coefficients: tuple[float, ...]        # highest power first
    lo_deg: float                          # its domain; outside it the correction is held at the nearer edge
    hi_deg: float
    equation: str


@dataclass(frozen=True)
class ExactKinematics:
    """The kinematics as real-number expressions in the TRIG symbols (SymPy), and the corrections: what a
    floating-point backend computes directly."""

    even: sp.Expr                          # E = (l1^2 + l2^2)/2, nested for evaluation
    odd: sp.Expr                           # O = (l1^2 - l2^2)/2
    single_axis_l_sq: dict[str, tuple[sp.Expr, sp.Expr]]   # per axis: l_i^2 with the other angles at 0
    corrections: tuple[Correction, ...]
    #: parr_jacobian's H: half the derivatives of E and of O per radian, one per angle (alpha, beta, gamma),
    #: nested for evaluation (H_1k = dE_k + dO_k, H_2k = dE_k - dO_k)
    half_d_even: tuple[sp.Expr, ...] = ()
    half_d_odd: tuple[sp.Expr, ...] = ()

    def correction(self, motion: str, branch: str) -> Correction:
        return next(c for c in self.corrections if (c.motion, c.branch) == (motion, branch))


@dataclass(frozen=True)
class Lowered:
    angle_frac: int
    length_frac: int
    limits_q: dict[str, tuple[int, int]]   # MAW in the angle format (inclusive)
    l0: float                              # home length, mm (exact reference)
    l0_q: int
    functions: tuple[FunctionIR, ...]
    length_range: tuple[float, float]      # proven range of l over the MAW, mm
    inputs: Inputs
    domains: tuple[Domain, ...]            # every motion's, in AXIS_MOTIONS order
    actuator: Actuator
    exact: ExactKinematics
    #: the actuators' reach (robot file actuator.leg_length_mm): (min, max) in mm and in the length format,
    #: rounded inwards (every written length lies in it)
    reach_mm: tuple[float, float] = (0.0, 0.0)
    reach_q: tuple[int, int] = (0, 0)
    reach_assumed: bool = False            # the robot file says the window is assumed, not measured
    #: parr_ik without its reach test: what parr_ik_track's actuator model calls (it tests its own command instead);
    #: emitted only with an actuator model (`uses_geometry`)
    geometry: FunctionIR | None = None
    #: parr_ik_track's design (fixedpoint.track_design.TrackDesign), set by the lowering
    track: TrackDesign | None = None
    #: the rates family's designs (fixedpoint.rates_design), in api.RATES order, set by the lowering
    rates: tuple[RatesDesign, ...] = ()

    @property
    def jacobian(self) -> RatesDesign | None:
        """parr_jacobian's design (None: a design lowered without the rates family)."""
        return self.rate_design("parr_jacobian")

    def rate_design(self, name: str) -> RatesDesign | None:
        return next((r for r in self.rates if r.name == name), None)

    @property
    def uses_geometry(self) -> bool:
        """parr_ik_track calls parr_ik's lengths without the reach test: an actuator model."""
        return self.geometry is not None and self.track is not None and bool(self.track.legs)

    @property
    def bound_mm(self) -> float:
        return max(f.bound for f in self.functions)

    @property
    def l0_error(self) -> float:
        """|PARR_L0 - l0|, mm: the home length's rounding to the length format, in every stroke y = l - PARR_L0."""
        return abs(self.l0_q * 2.0**-self.length_frac - self.l0)

    @property
    def bound_nm(self) -> int:
        return math.ceil(self.bound_mm * 1e6)

    def function(self, name: str) -> FunctionIR:
        return next(f for f in self.functions if f.name == name)
