"""Robot description: the geometry of eq. 5, the MAW of Table 1 and the actuator, validated on load."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from parr_codegen.inputs.tomlio import Origin, TableReader, read_toml_located, sha256_hex

ROBOT_SCHEMA = "parr-robot/1"
DEFAULT_ROBOT = Path(__file__).resolve().parent.parent / "data" / "robot.toml"
AXES = ("alpha", "beta", "gamma")

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Actuator:
    stroke_mm: float
    pulses_per_step: int
    mm_per_step: float

    @property
    def pulses_per_mm(self) -> float:
        return self.pulses_per_step / self.mm_per_step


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

    def limit(self, axis: str) -> tuple[float, float]:
        return self.limits_deg[axis]


def load_robot(path: str | Path = DEFAULT_ROBOT) -> Robot:
    """Load and validate a robot file; any defect raises InputError naming the file and key."""
    doc, raw, origin = read_toml_located(path)
    root = TableReader(path, doc, origin=origin)
    root.reject_unknown({"schema", "name", "geometry", "limits_deg", "actuator"})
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
    act.reject_unknown({"stroke_mm", "pulses_per_step", "mm_per_step"})
    actuator = Actuator(act.number("stroke_mm", positive=True), act.integer("pulses_per_step", minimum=1),
                        act.number("mm_per_step", positive=True))
    def vec(key: str) -> Vec3:
        x, y, z = geo.numbers(key, length=3)
        return (x, y, z)

    return Robot(name=root.string("name"), r_M=vec("r_M"), B=(vec("B1"), vec("B2")), A=(vec("A1"), vec("A2")),
                 limits_deg=limits, actuator=actuator, source_name=Path(path).name, sha256=sha256_hex(raw),
                 origin=origin)
