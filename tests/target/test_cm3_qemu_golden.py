"""The emulated on-target golden run: the committed generated C on a QEMU Cortex-M3 equals the host build bit
for bit, and stays within its own bound macro (PARR_ERROR_BOUND_IK_NM, ...) of the mpmath reference, on every golden vector."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mpmath
import pytest

from parr_codegen import api
from parr_codegen.api import Family, Status
from parr_codegen.inputs.calibration import AXIS_MOTIONS, Calibration, load_calibration
from parr_codegen.inputs.robot import Robot, load_robot
from parr_codegen.kinematics.reference import mp_function_lengths
from parr_codegen.target import golden
from parr_codegen.target.build import FIRMWARE_DIR, header_constants
from parr_codegen.target.toolchain import ToolchainError, cross_compile, cross_link
from parr_codegen.target.vectors import Case, Limits, golden_cases, render_header

OK, OUT_OF_RANGE, OUTSIDE_CALIBRATION = Status.OK, Status.OUT_OF_RANGE, Status.OUTSIDE_CALIBRATION
OUT_OF_REACH = Status.OUT_OF_REACH
UNTOUCHED = 0x5A5A5A5A


@dataclass
class Run:
    cases: list[Case]
    consts: dict[str, int]
    host: list[golden.Output]
    target: list[golden.Output]


@pytest.fixture(scope="module")
def run(qemu: str, host_gcc: str, committed_gen: Path, tmp_path_factory: pytest.TempPathFactory) -> Run:
    work = tmp_path_factory.mktemp("golden")
    consts = header_constants(committed_gen, work)
    cases = golden_cases(Limits.from_constants(consts), load_calibration())
    header = render_header(cases)
    host = golden.parse_output(golden.run_host(golden.build_host_runner(committed_gen, header, work / "host")),
                               len(cases))
    image = golden.build_qemu_image(committed_gen, header, work / "cm3")
    target = golden.parse_output(golden.run_qemu(image), len(cases))
    return Run(cases, consts, host, target)


def test_golden_vectors_cover_the_maw_and_its_edges(run: Run) -> None:
    per_fn = {fn.name: sum(c.function == fn.name for c in run.cases) for fn in api.FUNCTIONS}
    assert all(n >= 1000 for n in per_fn.values()), per_fn
    assert any(c.args[0] == -(2**31) for c in run.cases) and any(c.args[0] == 2**31 - 1 for c in run.cases)


def test_target_equals_host_bit_for_bit(run: Run) -> None:
    diffs = [(c, h, t) for c, h, t in zip(run.cases, run.host, run.target) if h != t]
    shown = "\n".join(f"{c.function}{c.args}: host {h} target {t}" for c, h, t in diffs[:10])
    assert not diffs, f"{len(diffs)} of {len(run.cases)} cases differ:\n{shown}"


def _in(v: int, lo_hi: tuple[int, int]) -> bool:
    return lo_hi[0] <= v <= lo_hi[1]


def _reach(case: Case, ref: tuple[mpmath.mpf, mpmath.mpf], consts: dict[str, int]) -> set[str]:
    """"in", "out" or both: the exact lengths against the actuators' reach, up to the function's proven bound."""
    scale = mpmath.mpf(2) ** consts["LENGTH_FRAC_BITS"]
    bound = mpmath.mpf(consts[f"ERROR_BOUND_{case.function[5:].upper()}_NM"]) / 10**6 + 1 / scale
    lo, hi = consts["LEG_LENGTH_MIN"] / scale, consts["LEG_LENGTH_MAX"] / scale
    if all(lo + bound <= r <= hi - bound for r in ref):
        return {"in"}
    if any(r < lo - bound or r > hi + bound for r in ref):
        return {"out"}
    return {"in", "out"}


def _expected_status(case: Case, lim: Limits, cal: Calibration, reach: set[str]) -> set[int]:
    """Status by the API's rules; within one LSB of a calibration domain edge, or within the bound of the
    actuators' reach, either answer is accepted."""
    fn = api.function(case.function)
    if not all(_in(v, lim.of(ax)) for v, ax in zip(case.args, fn.angles)):
        return {OUT_OF_RANGE}
    refused = {OUT_OF_REACH} if "out" in reach else set()
    if "in" not in reach:
        return refused
    return _written_status(case, fn, lim, cal) | refused


def _written_status(case: Case, fn: api.Function, lim: Limits, cal: Calibration) -> set[int]:
    """The status of a call that writes len: by the calibration domains."""
    if fn.family is Family.IK:
        return {OK}
    assert fn.family is Family.SINGLE_AXIS, fn
    axis, theta = fn.axis, case.args[0]
    motion = AXIS_MOTIONS[axis][0 if theta >= 0 else 1]
    one = 2**lim.angle_frac_bits
    verdicts = set()
    for branch in ("l1", "l2"):
        lo, hi = (x * one for x in cal.get(motion, branch).domain_deg)
        if lo + 1 < theta < hi - 1:
            verdicts.add(OK)
        elif theta < lo - 1 or theta > hi + 1:
            verdicts.add(OUTSIDE_CALIBRATION)
        else:
            verdicts.add(-1)
    if OUTSIDE_CALIBRATION in verdicts:
        return {OUTSIDE_CALIBRATION}
    return {OK} if verdicts == {OK} else {OK, OUTSIDE_CALIBRATION}


def _reference(case: Case, robot: Robot, cal: Calibration, frac_bits: int) -> tuple[mpmath.mpf, mpmath.mpf]:
    angles = [mpmath.mpf(v) / 2**frac_bits for v in case.args]
    return mp_function_lengths(api.function(case.function), robot, cal, *angles)


def test_target_statuses_and_untouched_outputs(run: Run) -> None:
    lim, cal, robot = Limits.from_constants(run.consts), load_calibration(), load_robot()
    seen = set()
    for case, out in zip(run.cases, run.target):
        fn = api.function(case.function)
        inside = all(_in(v, lim.of(ax)) for v, ax in zip(case.args, fn.angles))
        reach = _reach(case, _reference(case, robot, cal, run.consts["ANGLE_FRAC_BITS"]), run.consts) if inside \
            else {"in"}
        assert out.status in _expected_status(case, lim, cal, reach), (case, out)
        seen.add(out.status)
        assert out.servo == UNTOUCHED, (case, out)   # only parr_ik_track writes it
        if out.status in (OUT_OF_RANGE, OUT_OF_REACH):
            assert (out.len0, out.len1) == (UNTOUCHED, UNTOUCHED), (case, out)
        else:
            assert run.consts["LEG_LENGTH_MIN"] <= min(out.len0, out.len1) <= max(out.len0, out.len1) \
                <= run.consts["LEG_LENGTH_MAX"], (case, out)
    assert {OK, OUT_OF_RANGE, OUTSIDE_CALIBRATION, OUT_OF_REACH} <= seen


def test_target_within_error_bound_of_reference(run: Run) -> None:
    robot, cal = load_robot(), load_calibration()
    scale = mpmath.mpf(2) ** run.consts["LENGTH_FRAC_BITS"]
    worst: dict[str, float] = {}
    for case, out in zip(run.cases, run.target):
        if out.status in (OUT_OF_RANGE, OUT_OF_REACH):   # nothing written
            continue
        ref = _reference(case, robot, cal, run.consts["ANGLE_FRAC_BITS"])
        err = max(abs(mpmath.mpf(v) / scale - r) for v, r in zip((out.len0, out.len1), ref)) * 10**6
        worst[case.function] = max(worst.get(case.function, 0.0), float(err))
        macro = f"ERROR_BOUND_{case.function[5:].upper()}_NM"   # each function's own proven bound
        bound = run.consts[macro]
        assert 0 < bound <= run.consts["ERROR_BOUND_NM"]
        assert err <= bound, f"{case.function}{case.args}: {float(err):.1f} nm > PARR_{macro} {bound}"
    print("max |error| on target, nm:", {k: round(v, 1) for k, v in worst.items()})


def test_hang_or_fault_fails_within_the_timeout(qemu: str, tmp_path: Path) -> None:
    """An image that faults (undefined instruction -> HardFault -> trap loop) must not stall the suite."""
    src = tmp_path / "fault.c"
    src.write_text("int main(void);\nint main(void)\n{\n    __asm__ volatile(\"udf #0\");\n    return 0;\n}\n")
    objs = [tmp_path / "startup.o", tmp_path / "fault.o"]
    cross_compile(FIRMWARE_DIR / "startup.c", objs[0])
    cross_compile(src, objs[1])
    elf = tmp_path / "fault.elf"
    cross_link(objs, elf, ["--specs=nano.specs", "-nostartfiles", f"-L{FIRMWARE_DIR}",
                           "-T", str(golden.C_DIR / "lm3s6965evb.ld")])
    with pytest.raises(ToolchainError, match="did not exit"):
        golden.run_qemu(elf, timeout=3.0)
