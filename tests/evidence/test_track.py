"""parr_ik_track's evidence: the invariant box holds parr_track_init's state, Eva proves one call from any state of
the box (every int32 input) on actuator calibrations, and a broken clamp or a wrong state bound is caught."""

from __future__ import annotations

import re

import pytest
from track_helpers import actuator_calibration

from parr_codegen.codegen.generate import design, generate
from parr_codegen.evidence import driver, eva, track
from parr_codegen.evidence.boxes import check_partition
from parr_codegen.fixedpoint.model import track_init
from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION, load_calibration
from parr_codegen.inputs.robot import DEFAULT_ROBOT, load_robot

@pytest.fixture(scope="module", params=["mild", "backlash"])
def setup(request):
    robot = load_robot(DEFAULT_ROBOT)
    cal = actuator_calibration(load_calibration(DEFAULT_CALIBRATION), request.param)
    return robot, cal, design(robot, cal)


def _track_part(low):
    """parr_ik_track's input boxes, wherever the partition lists them."""
    (fb,) = [p for p in driver.partition(low) if p.function == "parr_ik_track"]
    return fb


def _prove(robot, cal, low, tmp_path, edit=None, state=None) -> list[eva.JobResult]:
    for name, text in generate(robot, cal, lowered=low).items():
        (tmp_path / name).write_text(edit(text) if edit and name.endswith(".c") else text)
    fb = _track_part(low)
    out = []
    for j in driver.track_jobs(low, fb):
        text = j.driver if state is None else state(j.driver)
        (tmp_path / f"{j.name}.c").write_text(text)
        out.append(eva.run_job(j.name, j.function, [tmp_path / f"{j.name}.c", tmp_path / "parr_kinematics.c",
                                                    f"-cpp-extra-args=-I{tmp_path}"], len(j.boxes),
                               tmp_path / f"{j.name}.log", j.use_spec))
    return out


def test_state_box_holds_the_initial_state_and_bounds_each_play_by_its_width(setup):
    _, _, low = setup
    box = track.state_box(low.track)
    init = track_init(low.track)
    assert len(box) == len(init) == low.track.state_words
    assert all(w.lo <= x <= w.hi for w, x in zip(box, init))
    plays = [p for leg in low.track.legs for p in leg.plays]
    assert [(w.lo, w.hi) for w in box[2:]] == [(-p.width_q, p.width_q) for p in plays]


def test_input_boxes_cover_int32_cubed(setup):
    _, _, low = setup
    fb = _track_part(low)
    check_partition(fb)
    assert fb.function == "parr_ik_track" and fb.count("out of range") == 6


@pytest.mark.usefixtures("frama_c")
def test_eva_proves_track_from_any_state_of_the_box(setup, tmp_path):
    res = _prove(*setup, tmp_path)
    assert [r.proven for r in res] == [True, True], [str(a) for r in res for a in r.alarms + r.unproven]


@pytest.mark.usefixtures("frama_c")
def test_a_removed_clamp_is_caught(setup, tmp_path):
    """Without the lower clamp of the rising update, d = d - dv can leave [-r', r']: the state assertion fails."""
    def edit(text):
        return re.sub(r"const int32_t d = \(e < -(INT32_C\(\d+\))\) \? -\1 : e;", "const int32_t d = e;", text)
    res = _prove(*setup, tmp_path, edit=edit)
    maw = res[1]
    assert not maw.proven
    assert any(u.text.startswith("user assertion") and "t.play[" in u.text for u in maw.unproven)


@pytest.mark.usefixtures("frama_c")
def test_a_wrong_state_bound_is_caught(setup, tmp_path):
    """A wrong invariant: a play box 1 LSB narrower than [-r', r'] is not preserved (a call can move d to -/+r')."""
    _, _, low = setup
    p = low.track.legs[0].plays[0]
    narrow = f"{-p.width_q + 1} <= t.play[0] <= {p.width_q - 1}"
    res = _prove(*setup, tmp_path, state=lambda d: d.replace(f"{-p.width_q} <= t.play[0] <= {p.width_q}", narrow)
                 .replace(f"t.play[0] = Frama_C_interval({-p.width_q}, {p.width_q})",
                          f"t.play[0] = Frama_C_interval({-p.width_q + 1}, {p.width_q - 1})"))
    assert not res[1].proven
    assert any(str(p.width_q - 1) in u.text for u in res[1].unproven)
