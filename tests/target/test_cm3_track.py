"""parr_ik_track on an emulated Cortex-M3 (QEMU): one state along a control sequence, bit for bit with the host
build and the bit-exact model, for the committed (paper-model) firmware and for actuator-model calibrations."""

from __future__ import annotations

import numpy as np
import pytest
from track_helpers import actuator_calibration

from parr_codegen.codegen.generate import design, generate
from parr_codegen.codegen.track import lower_track
from parr_codegen.api import Status
from parr_codegen.fixedpoint.model import run_track
from parr_codegen.inputs.calibration import load_calibration
from parr_codegen.inputs.robot import load_robot
from parr_codegen.target import golden
from parr_codegen.target.build import header_constants
from parr_codegen.target.vectors import Limits, render_header, track_cases

PARR_OUT_OF_RANGE = Status.OUT_OF_RANGE
UNTOUCHED = 0x5A5A5A5A


def _model(cases, track, low) -> list[tuple[int, int, int, int]]:
    """The model's answer to every case: init resets the state, parr_ik_track runs in order on it."""
    out, state = [], None
    for c in cases:
        if c.function == "parr_track_init":
            state = None
            out.append((0, UNTOUCHED, UNTOUCHED, UNTOUCHED))
            continue
        status, res, state = run_track(track, low, [np.array([a]) for a in c.args], state=state,
                                       prior=np.array([[UNTOUCHED] * 3]))
        out.append((int(status[0]), int(res[0, 0]), int(res[0, 1]), int(res[0, 2])))
    return out


def _folder(tmp_path_factory, variant):
    robot, cal = load_robot(), load_calibration()
    if variant == "committed":
        from target.conftest import COMMITTED_GEN
        return COMMITTED_GEN, robot, cal
    cal = actuator_calibration(cal, variant)
    folder = tmp_path_factory.mktemp(f"gen_{variant}")
    for name, text in generate(robot, cal).items():
        (folder / name).write_text(text)
    return folder, robot, cal


@pytest.mark.parametrize("variant", ["committed", "mild", "backlash", "take-up", "mild+servo"])
def test_track_on_qemu_equals_host_and_model(variant: str, qemu: str, host_gcc: str,
                                             tmp_path_factory: pytest.TempPathFactory) -> None:
    folder, robot, cal = _folder(tmp_path_factory, variant)
    work = tmp_path_factory.mktemp(f"track_{variant}")
    consts = header_constants(folder, work)
    cases = track_cases(Limits.from_constants(consts))
    header = render_header(cases)
    host = golden.parse_output(golden.run_host(golden.build_host_runner(folder, header, work / "host")), len(cases))
    target = golden.parse_output(golden.run_qemu(golden.build_qemu_image(folder, header, work / "cm3")), len(cases))
    diffs = [k for k, (h, t) in enumerate(zip(host, target)) if h != t]
    assert not diffs, f"{len(diffs)} calls differ, first {cases[diffs[0]]}: {host[diffs[0]]} {target[diffs[0]]}"
    low = design(robot, cal)
    model = _model(cases, lower_track(cal, low), low)
    got = [(o.status, o.len0, o.len1, o.servo) for o in target]
    bad = [k for k, (m, g) in enumerate(zip(model, got)) if m != g]
    assert not bad, f"{len(bad)} calls differ from the model, first {cases[bad[0]]}: {model[bad[0]]} {got[bad[0]]}"
    assert sum(g[0] == PARR_OUT_OF_RANGE for g in got) >= 10
    assert all(g[1:] == (UNTOUCHED,) * 3 for g in got if g[0] == PARR_OUT_OF_RANGE)


def test_track_cases_exercise_reversals_and_reinit() -> None:
    cases = track_cases(Limits(16, (-45 * 65536, 30 * 65536), (-22 * 65536, 22 * 65536), (-36 * 65536, 36 * 65536)))
    assert sum(c.function == "parr_track_init" for c in cases) == 2
    alpha = [c.args[0] for c in cases if c.function == "parr_ik_track" and abs(c.args[0]) < 2**30]
    turns = sum(1 for a, b, c in zip(alpha, alpha[1:], alpha[2:]) if (b - a) * (c - b) < 0)
    assert turns >= 10
