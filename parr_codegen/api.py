"""The generated C API, defined once: its functions, their arguments, the status codes and the macros.

Everything that names a function of the API iterates over `FUNCTIONS`: the lowering (one lowering per entry),
the renderer (prototypes, docs, bound macros), the float backends, the golden vectors, the test runners'
dispatch (templates/harness/parr_dispatch.h.j2), the bench and the tests. Adding a function is one entry here
plus its lowering (codegen.lowering.LOWERINGS) and its reference (kinematics.reference.function_lengths).

This module imports nothing of the pipeline: every stage may depend on it.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum, IntEnum

#: the C type every angle argument and every length result has
WORD = "int32_t"
#: the output parameter every function writes: len[0] = l1, len[1] = l2
OUT_PARAM = "len"
N_OUTPUTS = 2
#: parr_ik_track's output parameter for the AD/AB servo's command (angle format)
SERVO_PARAM = "servo"
#: the overall proven bound (the maximum over the functions), nanometres
BOUND_MACRO = "PARR_ERROR_BOUND_NM"


class Status(IntEnum):
    """parr_status_t: the value every API function returns."""

    OK = 0
    OUT_OF_RANGE = 1
    OUTSIDE_CALIBRATION = 2
    OUT_OF_REACH = 3
    OVER_LIMIT = 4

    @property
    def c_name(self) -> str:
        return f"PARR_{self.name}"

    @property
    def doc(self) -> tuple[str, ...]:
        """Its comment in the header, one string per line."""
        return STATUS_DOCS[self]


STATUS_DOCS = {
    Status.OK: ("len written, inside the calibration domain (or uncalibrated parr_ik); every len[i] lies in",
                "[PARR_LEG_LENGTH_MIN, PARR_LEG_LENGTH_MAX]"),
    Status.OUT_OF_RANGE: ("an angle outside the MAW: len (and parr_ik_track's state) left untouched",),
    Status.OUTSIDE_CALIBRATION: ("inside the MAW, outside the polynomial's domain (parr_ik_track: a combined",
                                 "pose of the paper model, or a stroke outside the identified range): len",
                                 "written with the correction held at the nearer edge (never extrapolated);",
                                 "every len[i] lies in [PARR_LEG_LENGTH_MIN, PARR_LEG_LENGTH_MAX]"),
    Status.OUT_OF_REACH: ("inside the MAW, but a leg length the function would write leaves the",
                          "actuators' reach [PARR_LEG_LENGTH_MIN, PARR_LEG_LENGTH_MAX]: len (and",
                          "parr_ik_track's state) left untouched; hold the last command"),
    Status.OVER_LIMIT: ("parr_ik_rates: len and rate written, but a leg speed may exceed the",
                        "actuators' PARR_MAX_SPEED: do not command it; scale the angle rates down"),
}

#: the statuses under which a function has written len (each len[i] then lies within the actuators' reach)
WRITTEN = (Status.OK, Status.OUTSIDE_CALIBRATION)


class Family(Enum):
    """How a function is computed, which decides its lowering, its float baseline and its reference."""

    IK = "ik"                     # eqs. 4-5 for any pose of the MAW, uncalibrated
    SINGLE_AXIS = "single_axis"   # one angle, the others 0, calibrated: geometry + correction polynomial
    RATES = "rates"               # derivatives of eqs. 4-5 (the Jacobian): not lengths, their own output shape


@dataclass(frozen=True)
class State:
    """A caller-owned state the function reads and updates, passed first by pointer (`type *param`)."""

    c_type: str                   # e.g. "parr_track_t"
    param: str                    # e.g. "t"
    init: str                     # the function that sets it to its state after homing, e.g. "parr_track_init"


@dataclass(frozen=True)
class Function:
    """One function of the API: parr_status_t name([State *s,] int32_t angle..., int32_t len[2])."""

    name: str
    angles: tuple[str, ...]       # the angle arguments, in order; each is an axis of the MAW (alpha, beta, gamma)
    family: Family
    doc: str                      # what it computes (header and source comment)
    method: str                   # how (source comment)
    calibrated: bool              # applies the calibration's correction (its domains matter)
    instructions_max: int         # budget: mean Cortex-M3 instructions per call in the calibration domain (bench)
    state: State | None = None
    #: what PARR_OUTSIDE_CALIBRATION means for it ("" when it never returns it)
    outside_calibration: str = ""
    #: further output parameters after len, e.g. "int32_t *servo"
    extra_params: tuple[str, ...] = ()
    #: the output parameter's declaration when it is not len[2] (the rates family: "int32_t jac[2][3]")
    output: str = ""
    #: the bound macro's unit suffix: "_NM" for lengths; "" where the header states the unit (mm/deg outputs)
    bound_suffix: str = "_NM"
    #: int32 arguments after the angles, each tested against its limit like an angle (parr_ik_rates' angle rates)
    rate_args: tuple[str, ...] = ()
    #: further input parameters (C declarations) after those, before the output (parr_joint_torques' forces)
    inputs: tuple[str, ...] = ()

    @property
    def macro_stem(self) -> str:
        """parr_ik_dopl -> IK_DOPL, the stem of the function's macros."""
        return self.name.removeprefix("parr_").upper()

    @property
    def bound_macro(self) -> str:
        """Its proven bound (nanometres for a length function)."""
        return f"PARR_ERROR_BOUND_{self.macro_stem}{self.bound_suffix}"

    @property
    def params(self) -> tuple[str, ...]:
        """The C parameter declarations, in order."""
        state = (f"{self.state.c_type} *{self.state.param}",) if self.state else ()
        out = self.output or f"{WORD} {OUT_PARAM}[{N_OUTPUTS}]"
        return (*state, *(f"{WORD} {a}" for a in self.angles + self.rate_args), *self.inputs, out, *self.extra_params)

    @property
    def signature(self) -> str:
        return f"{self.name}({', '.join(self.params)})"

    @property
    def axis(self) -> str:
        """The one angle of a single-axis function."""
        if len(self.angles) != 1:
            raise ValueError(f"{self.name} has {len(self.angles)} angle arguments, not one")
        return self.angles[0]


FUNCTIONS: tuple[Function, ...] = (
    Function(
        "parr_ik", ("alpha", "beta", "gamma"), Family.IK,
        "Uncalibrated inverse kinematics, eqs. 4-5: l_i = |R_OM B_i - A_i| for any pose of the MAW.",
        "sin/cos by polynomials in a normalised angle (less a phase that every (cos, sin) pair of l^2 shares, "
        "where there is one); l^2 = E +- O (eq. 4 squared, legs share E and O); sqrt by a table of cubic "
        "segments (or one polynomial) on the proven l^2 interval of the MAW.",
        calibrated=False, instructions_max=147),   # 139 before the reach test, which may cost 8
    Function(
        "parr_ik_dopl", ("alpha",), Family.SINGLE_AXIS,
        "Calibrated lengths in DO/PL (beta = gamma = 0), eqs. 19-20: l_i = |R_OM B_i - A_i| + dl(alpha), "
        "dl from eq. 13 (alpha >= 0) or eq. 14 (alpha < 0).",
        "geometry and calibration folded into one polynomial per piece, fitted at generation time.",
        calibrated=True, instructions_max=38,
        outside_calibration="alpha outside the DO or PL domain: the correction is held at the domain's nearer edge"),
    Function(
        "parr_ik_inev", ("beta",), Family.SINGLE_AXIS,
        "Calibrated lengths in IN/EV (alpha = gamma = 0), eqs. 21-22: l_i = |R_OM B_i - A_i| + dl_i(beta), "
        "dl_i from eqs. 15/17 (beta >= 0) or eqs. 16/18 (beta < 0).",
        "geometry and calibration folded into one polynomial per piece and branch, fitted at generation time.",
        calibrated=True, instructions_max=46,
        outside_calibration="beta outside the IN or EV domain: the correction is held at the domain's nearer edge"),
)

#: the stateful entry points: declared by every header like FUNCTIONS, but lowered by codegen/track.py and called
#: along sequences on one state (tests, bench, golden runs), not through the per-point dispatch of FUNCTIONS
STATEFUL: tuple[Function, ...] = (
    Function(
        "parr_ik_track", ("alpha", "beta", "gamma"), Family.IK,
        "Calibrated whole leg lengths to command (same format and meaning as parr_ik: stroke = len[i] - PARR_L0), "
        "and the AD/AB servo's command (*servo, angle format).",
        "parr_ik, then per leg (and for the servo) h^-1 (a polynomial kernel) and the inverse Prandtl-Ishlinskii "
        "operator on *t.",
        calibrated=True, instructions_max=400, state=State("parr_track_t", "t", "parr_track_init"),
        extra_params=(f"{WORD} *{SERVO_PARAM}",)),
)

#: parr_ik_rates' second output: rate[i] = d l_i/dt (mm/s, the speed format)
RATE_PARAM = "rate"
#: the formats of the angle rates (parr_ik_rates' inputs) and the leg speeds (its outputs), header macros
RATE_FRAC_MACRO = "PARR_RATE_FRAC_BITS"
SPEED_FRAC_MACRO = "PARR_SPEED_FRAC_BITS"
#: the inputs' and outputs' limits (robot file max_rate_deg_s, actuator.max_speed_mm_s) in those formats
MAX_RATE_MACRO = "PARR_MAX_RATE"
MAX_SPEED_MACRO = "PARR_MAX_SPEED"
#: parr_joint_torques' inputs and output: force[i] (N, the force format), servo_torque and torque[k] (N m, the
#: torque format); their formats and the inputs' limits (robot file actuator.max_force_n, servo.max_torque_nm)
FORCE_PARAM = "force"
SERVO_TORQUE_PARAM = "servo_torque"
TORQUE_PARAM = "torque"
FORCE_FRAC_MACRO = "PARR_FORCE_FRAC_BITS"
TORQUE_FRAC_MACRO = "PARR_TORQUE_FRAC_BITS"
MAX_FORCE_MACRO = "PARR_MAX_FORCE"
MAX_SERVO_TORQUE_MACRO = "PARR_MAX_SERVO_TORQUE"
#: the output parameter of the rates family: jac[i][k] = d l_i / d angle_k (mm/deg)
JACOBIAN_PARAM = "jac"
JACOBIAN_SHAPE = (2, 3)
#: its fixed-point format (fraction bits), a header macro
JACOBIAN_FRAC_MACRO = "PARR_JACOBIAN_FRAC_BITS"

#: the rates and forces family: declared by the header like FUNCTIONS, with their own output shape, lowering
#: (codegen/jacobian.py), template partial (templates/_jacobian.*.j2) and model (fixedpoint.model.run_jacobian);
#: not through the len[2] paths of FUNCTIONS
RATES: tuple[Function, ...] = (
    Function(
        "parr_jacobian", ("alpha", "beta", "gamma"), Family.RATES,
        "Velocity Jacobian of eqs. 4-5: jac[i][k] = d l_i / d angle_k (i: l1, l2; k: alpha, beta, gamma), mm/deg in "
        "the Jacobian format (PARR_JACOBIAN_FRAC_BITS), at any pose of the MAW, uncalibrated.",
        "parr_ik's sin/cos kernels and l^2 = E +- O (the same ops, so the same lengths and reach test); "
        "H_ik = (1/2) d(l_i^2)/d angle_k = dE_k +- dO_k as polynomials in the same sin/cos; (pi/180)/l_i by a "
        "table of cubic segments on the proven l^2 interval (no division); jac = H (pi/180)/l.",
        calibrated=False, instructions_max=235,   # 1.6 x parr_ik's budget
        output=f"{WORD} {JACOBIAN_PARAM}[{JACOBIAN_SHAPE[0]}][{JACOBIAN_SHAPE[1]}]", bound_suffix=""),
    Function(
        "parr_ik_rates", ("alpha", "beta", "gamma"), Family.RATES,
        "Leg lengths and leg speeds for angle rates: len as parr_ik; rate[i] = d l_i/dt = sum_k (d l_i / d angle_k) "
        "d angle_k/dt, mm/s in the speed format (PARR_SPEED_FRAC_BITS), for angle rates in deg/s in the rate format "
        "(PARR_RATE_FRAC_BITS), at any pose of the MAW, uncalibrated.",
        "calls parr_jacobian for J and parr_ik for len (their code once in flash, their statuses and reach test); "
        "rate_i = sum_k J_ik d angle_k/dt: three products per leg (no division).",
        calibrated=False, instructions_max=235,   # 1.6 x parr_ik's budget, lengths and rates together
        rate_args=("dalpha", "dbeta", "dgamma"), extra_params=(f"{WORD} {RATE_PARAM}[{N_OUTPUTS}]",),
        bound_suffix="_NM_S"),
    Function(
        "parr_joint_torques", ("alpha", "beta", "gamma"), Family.RATES,
        "Joint torques of the actuators' efforts (virtual work): torque = J^T force + e_gamma servo_torque, J in m/rad, "
        "so that force . l' + servo_torque gamma' = torque . (alpha', beta', gamma'); forces in N (PARR_FORCE_FRAC_BITS, "
        "positive extends its leg), torques in N m (PARR_TORQUE_FRAC_BITS) about alpha, beta, gamma, at any pose of "
        "the MAW, uncalibrated.",
        "calls parr_jacobian for J (its code once in flash, its statuses and reach test); g_i = force_i 180/(1000 pi) "
        "(J in mm/deg to m/rad); torque_k = J_1k g_1 + J_2k g_2, plus servo_torque about gamma (no division).",
        calibrated=False, instructions_max=235,   # 1.6 x parr_ik's budget
        inputs=(f"const {WORD} {FORCE_PARAM}[{N_OUTPUTS}]", f"{WORD} {SERVO_TORQUE_PARAM}"),
        output=f"{WORD} {TORQUE_PARAM}[3]", bound_suffix="_UNM"),
)

#: the most angle arguments a function takes (the test runners' record width)
MAX_ANGLES = max(len(f.angles) for f in FUNCTIONS)


def function(name: str) -> Function:
    """The API entry of that name."""
    for f in FUNCTIONS:
        if f.name == name:
            return f
    raise KeyError(f"no API function {name!r} (the API: {', '.join(f.name for f in FUNCTIONS)})")


def function_id(name: str) -> int:
    """The function's number in the test runners' records: its index in FUNCTIONS."""
    return FUNCTIONS.index(function(name))


def of_family(family: Family) -> tuple[Function, ...]:
    return tuple(f for f in FUNCTIONS if f.family is family)


def single_axis_function(axis: str) -> Function:
    """The calibrated single-axis function of an axis (alpha -> parr_ik_dopl)."""
    return next(f for f in of_family(Family.SINGLE_AXIS) if f.axis == axis)


#: the actuators' reach (robot file actuator.leg_length_mm) in the length format, inclusive
REACH_MACROS = ("PARR_LEG_LENGTH_MIN", "PARR_LEG_LENGTH_MAX")


def limit_macro(axis: str, end: str) -> str:
    """PARR_ALPHA_MIN ...: an axis' MAW limit in the angle format (end: MIN or MAX)."""
    return f"PARR_{axis.upper()}_{end}"


def domain_macro(motion: str, end: str) -> str:
    """PARR_DO_DOMAIN_MIN ...: a motion's calibration domain in the angle format (end: MIN or MAX)."""
    return f"PARR_{motion}_DOMAIN_{end}"
