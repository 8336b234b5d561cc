"""Robot description: the geometry of eq. 5, the MAW of Table 1, the actuators, the AD/AB servo and the rate range,
validated on load."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from parr_codegen.inputs.tomlio import Origin, TableReader, read_toml_located, sha256_hex

ROBOT_SCHEMA = "parr-robot/1"
DEFAULT_ROBOT = Path(__file__).resolve().parent.parent / "data" / "robot.toml"
AXES = ("alpha", "beta", "gamma")

Vec3 = tuple[float, float, float]


#: the largest correction a plausible calibration makes, mm, when the robot file does not say (the paper's stay below
#: about 2 mm inside their domains; a unit slip in a calibration gives hundreds)
DEFAULT_MAX_CORRECTION_MM = 5.0
#: the range of a Prandtl-Ishlinskii operator's overall slope (gain + sum of weights) a plausible model has, when
#: the robot file does not say (the simulated actuators: about 0.96)
DEFAULT_OPERATOR_SLOPE = (0.5, 2.0)
#: the rate and force limits when the robot file does not say: the bundled file's values, all ASSUMPTIONS (the paper
#: gives none; robot.toml says why each is what it is)
DEFAULT_MAX_SPEED_MM_S = 30.0
DEFAULT_MAX_FORCE_N = 1000.0
DEFAULT_MAX_TORQUE_NM = 10.0
DEFAULT_MAX_RATE_DEG_S = 30.0
#: the open-closed range (0, max] each limit must lie in: beyond it only a unit slip explains the number (m/s typed
#: as mm/s is 1000x too small and still positive, so the floors are not 0 but what no ankle robot would have)
PLAUSIBLE = {"max_speed_mm_s": (0.1, 1000.0), "max_force_n": (1.0, 50_000.0), "max_torque_nm": (0.01, 1000.0),
             "max_rate_deg_s": (0.1, 360.0)}
#: the rod's travel per pulse, mm_per_step / pulses_per_step (a step is pulses_per_step pulses): a stepper or servo
#: drive on a screw moves between 0.1 um and 1 mm per pulse; the bundled 1.875 mm per 100 pulses is 18.75 um.
#: 1875 (um typed as mm) is 18.75 mm per pulse, 0.001875 (m) 0.019 um
MM_PER_PULSE = (1e-4, 1.0)


@dataclass(frozen=True)
class Actuator:
    """The linear actuators: stroke, pulse scale, physical reach, and what a plausible calibration of them is."""

    stroke_mm: float
    pulses_per_step: int
    mm_per_step: float
    #: whole leg length at full retraction and full extension, mm (both legs); None when the file does not say
    #: (only `generate` and `check` need it: they refuse such a file, naming the key)
    leg_length_mm: tuple[float, float] | None = None
    #: the window is an assumption, not a measurement of the mounting (the generated header says so)
    leg_length_assumed: bool = False
    max_correction_mm: float = DEFAULT_MAX_CORRECTION_MM
    operator_slope: tuple[float, float] = DEFAULT_OPERATOR_SLOPE
    #: the largest rod speed (mm/s) and push/pull force (N) of either actuator: what the isokinetic speeds and the
    #: future force map are checked against
    max_speed_mm_s: float = DEFAULT_MAX_SPEED_MM_S
    max_force_n: float = DEFAULT_MAX_FORCE_N

    @property
    def pulses_per_mm(self) -> float:
        return self.pulses_per_step / self.mm_per_step


#: a servo model's plausibility limits ([servo]): the largest correction it may command, degrees, and the range of
#: its overall slope (a gear train loses a fraction of a degree; 3 deg is 10x that and a 5 % gain error over 36 deg)
DEFAULT_SERVO_MAX_CORRECTION_DEG = 3.0
DEFAULT_SERVO_SLOPE = (0.5, 2.0)


@dataclass(frozen=True)
class Servo:
    """The AD/AB servo that drives gamma directly (no leg): its torque limit, and what a calibration's model of it
    may plausibly do (inputs/servo.py)."""

    max_torque_nm: float = DEFAULT_MAX_TORQUE_NM
    max_correction_deg: float = DEFAULT_SERVO_MAX_CORRECTION_DEG
    operator_slope: tuple[float, float] = DEFAULT_SERVO_SLOPE


@dataclass(frozen=True)
class Robot:
    """Everything of the mechanism that the kinematics needs; nothing of it is hard-coded elsewhere."""

    name: str
    r_M: Vec3
    B: tuple[Vec3, Vec3]          # spherical joints, moving frame, mm
    A: tuple[Vec3, Vec3]          # universal joints, fixed frame, mm
    limits_deg: dict[str, tuple[float, float]]
    actuator: Actuator
    source_name: str = "robot.toml"
    sha256: str = ""
    #: the file and the line of each key, so that a later check (a generated constant) can point at its input
    origin: Origin = field(default_factory=lambda: Origin(Path("robot.toml")), compare=False, hash=False, repr=False)
    servo: Servo = Servo()
    #: |d angle / dt| <= this for each of alpha, beta, gamma: the range of joint-angle-rate inputs, deg/s
    max_rate_deg_s: float = DEFAULT_MAX_RATE_DEG_S

    def limit(self, axis: str) -> tuple[float, float]:
        return self.limits_deg[axis]

    def leg_window(self) -> tuple[float, float]:
        """actuator.leg_length_mm; a file without it is an error naming the key (what generate and check need)."""
        window = self.actuator.leg_length_mm
        if window is None:
            raise self.origin.error("actuator", "missing key leg_length_mm: the whole leg length [min, max] in mm at "
                                                "full retraction and full extension (the generated C refuses commands "
                                                "outside it with PARR_OUT_OF_REACH)")
        return window


def load_robot(path: str | Path = DEFAULT_ROBOT) -> Robot:
    """Load and validate a robot file; any defect raises InputError naming the file and key."""
    doc, raw, origin = read_toml_located(path)
    root = TableReader(path, doc, origin=origin)
    root.reject_unknown({"schema", "name", "geometry", "limits_deg", "actuator", "servo", "rates"})
    schema = root.string("schema")
    if schema != ROBOT_SCHEMA:
        raise root.error("schema", f"unsupported schema {schema!r} (expected {ROBOT_SCHEMA!r})")
    geo = root.sub("geometry")
    geo.reject_unknown({"r_M", "B1", "B2", "A1", "A2"})
    lim = root.sub("limits_deg")
    lim.reject_unknown(set(AXES))
    limits: dict[str, tuple[float, float]] = {}
    for axis in AXES:
        lo, hi = lim.numbers(axis, length=2)
        if not (-90.0 < lo <= 0.0 <= hi < 90.0 and lo < hi):
            raise lim.error(axis, f"limits must satisfy -90 < min <= 0 <= max < 90 (the home pose lies in the "
                                  f"MAW), got [{lo}, {hi}]")
        limits[axis] = (lo, hi)
    act = root.sub("actuator")
    act.reject_unknown({"stroke_mm", "pulses_per_step", "mm_per_step", "leg_length_mm", "leg_length_assumed",
                        "max_correction_mm", "operator_slope", "max_speed_mm_s", "max_force_n"})

    def vec(key: str) -> Vec3:
        x, y, z = geo.numbers(key, length=3)
        return (x, y, z)

    r_M, B, A = vec("r_M"), (vec("B1"), vec("B2")), (vec("A1"), vec("A2"))
    actuator = _actuator(act, _home_lengths(r_M, B, A))
    servo = _servo(root)
    rate = _optional_table(root, "rates", "max_rate_deg_s", DEFAULT_MAX_RATE_DEG_S)
    return Robot(name=root.string("name"), r_M=r_M, B=B, A=A, limits_deg=limits, actuator=actuator,
                 source_name=Path(path).name, sha256=sha256_hex(raw), origin=origin, servo=servo,
                 max_rate_deg_s=rate)


def _optional_table(root: TableReader, table: str, key: str, default: float) -> float:
    """The one limit of an optional table ([servo], [rates]); a file without the table (or key) gets the default."""
    if not root.has(table):
        return default
    sub = root.sub(table)
    sub.reject_unknown({key})
    return _limit(sub, key, default)


def _servo(root: TableReader) -> Servo:
    """[servo] (optional): the torque limit, and a servo model's plausibility limits (degrees, slope range)."""
    if not root.has("servo"):
        return Servo()
    sub = root.sub("servo")
    sub.reject_unknown({"max_torque_nm", "max_correction_deg", "operator_slope"})
    corr = sub.number("max_correction_deg", positive=True) if sub.has("max_correction_deg") \
        else DEFAULT_SERVO_MAX_CORRECTION_DEG
    if corr > 20.0:
        raise sub.error("max_correction_deg", f"{corr:g} deg is more than 20 deg: no servo is that far off (a value "
                                              "in arcminutes is 60x its value in degrees)")
    return Servo(_limit(sub, "max_torque_nm", DEFAULT_MAX_TORQUE_NM), corr,
                 _slope(sub) if sub.has("operator_slope") else DEFAULT_SERVO_SLOPE)


def _slope(table: TableReader) -> tuple[float, float]:
    """operator_slope = [min, max] with 0 < min <= 1 <= max ([actuator] and [servo])."""
    s_lo, s_hi = table.numbers("operator_slope", length=2)
    if not 0.0 < s_lo <= 1.0 <= s_hi:
        raise table.error("operator_slope", f"must be [min, max] with 0 < min <= 1 <= max, got [{s_lo:g}, {s_hi:g}]")
    return s_lo, s_hi


def _limit(table: TableReader, key: str, default: float) -> float:
    """An optional rate or force limit: a finite number inside PLAUSIBLE[key], else an error naming file and key."""
    if not table.has(key):
        return default
    value = table.number(key, positive=True)
    lo, hi = PLAUSIBLE[key]
    if not lo <= value <= hi:
        raise table.error(key, f"{value:g} lies outside the plausible range [{lo:g}, {hi:g}] (the unit is in the key's "
                               "name: a number in another unit, m/s, kN or rad/s, is off by a large factor)")
    return value


def _mm_per_step(act: TableReader, pulses: int) -> float:
    """mm_per_step, refused when the travel per pulse it gives lies outside MM_PER_PULSE (a unit slip)."""
    mm = act.number("mm_per_step", positive=True)
    lo, hi = MM_PER_PULSE
    if not lo <= mm / pulses <= hi:
        raise act.error("mm_per_step", f"{mm:g} mm per {pulses} pulses is {mm / pulses:g} mm per pulse, outside the "
                                       f"plausible [{lo:g}, {hi:g}] mm (a number in um or m, not mm, is off by 1000)")
    return mm


def _home_lengths(r_M: Vec3, B: tuple[Vec3, Vec3], A: tuple[Vec3, Vec3]) -> tuple[float, float]:
    """l_i at alpha = beta = gamma = 0 (eq. 6): R_OM is the identity there."""
    return tuple(math.dist([r + b for r, b in zip(r_M, Bi)], Ai) for Bi, Ai in zip(B, A))  # type: ignore[return-value]


def _actuator(act: TableReader, home: tuple[float, float]) -> Actuator:
    """[actuator]: the stroke and pulse scale, the leg-length window (it must hold the home pose and fit the
    stroke) and the plausibility limits of a calibration."""
    stroke = act.number("stroke_mm", positive=True)
    window = None
    if act.has("leg_length_mm"):
        lo, hi = act.numbers("leg_length_mm", length=2)
        if not 0.0 < lo < hi:
            raise act.error("leg_length_mm", f"must be [min, max] with 0 < min < max, mm, got [{lo:g}, {hi:g}]")
        if hi - lo > stroke * (1 + 1e-12):
            raise act.error("leg_length_mm", f"spans {hi - lo:g} mm, more than the {stroke:g} mm stroke "
                                             "(actuator.stroke_mm): a leg cannot travel further than its actuator")
        for i, l0 in enumerate(home):
            if not lo <= l0 <= hi:
                raise act.error("leg_length_mm", f"[{lo:g}, {hi:g}] mm does not hold l{i + 1} = {l0:.3f} mm at the "
                                                 "home pose (eq. 6): the robot could not be homed")
        window = (lo, hi)
    max_corr = act.number("max_correction_mm", positive=True) if act.has("max_correction_mm") \
        else DEFAULT_MAX_CORRECTION_MM
    slope = _slope(act) if act.has("operator_slope") else DEFAULT_OPERATOR_SLOPE
    assumed = act.boolean("leg_length_assumed", False)
    if assumed and window is None:
        raise act.error("leg_length_assumed", "says leg_length_mm is assumed, but there is no leg_length_mm")
    pulses = act.integer("pulses_per_step", minimum=1)
    return Actuator(stroke, pulses, _mm_per_step(act, pulses),
                    leg_length_mm=window, leg_length_assumed=assumed, max_correction_mm=max_corr,
                    operator_slope=slope, max_speed_mm_s=_limit(act, "max_speed_mm_s", DEFAULT_MAX_SPEED_MM_S),
                    max_force_n=_limit(act, "max_force_n", DEFAULT_MAX_FORCE_N))
