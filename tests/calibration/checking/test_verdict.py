"""diff's verdict: independent runs of one robot are within repeatability, a 0.5 % gain change is significant."""

from __future__ import annotations

from pathlib import Path

import pytest

from parr_codegen.calibration.checking.verdict import decide
from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION, Calibration, calibration_to_toml
from tests.calibration.uncertainty_helpers import ROBOT, calibrated
from tests.conftest import cli


def _cal(seed: int, protocol: str, run: int, gain_shift: float = 0.0) -> Calibration:
    return calibrated(seed, protocol, run, gain_shift=gain_shift)[2].result.calibration


def _write(tmp_path: Path, name: str, cal: Calibration) -> Path:
    path = tmp_path / name
    path.write_text(calibration_to_toml(cal))
    return path


@pytest.mark.parametrize("seed", [0, 1])
def test_independent_runs_of_one_robot_are_within_repeatability(seed: int) -> None:
    verdict = decide(_cal(seed, "bidirectional", 0), _cal(seed, "bidirectional", 1), ROBOT)
    assert verdict is not None and not verdict.significant, [b for b in verdict.bands if b.significant]
    assert {b.model for b in verdict.bands} == {"paper", "actuator"} and len(verdict.bands) == 14


def test_independent_paper_protocol_runs_are_within_repeatability() -> None:
    verdict = decide(_cal(2, "paper", 0), _cal(2, "paper", 1), ROBOT)
    assert verdict is not None and not verdict.significant and len(verdict.bands) == 8


@pytest.mark.parametrize("seed", [0, 1])
def test_actuator_gains_half_a_percent_apart_are_significant(seed: int) -> None:
    verdict = decide(_cal(seed, "bidirectional", 0), _cal(seed, "bidirectional", 1, gain_shift=0.005), ROBOT)
    assert verdict is not None and verdict.significant
    flagged = {b.label for b in verdict.bands if b.significant and b.model == "actuator"}
    assert {"DO/PL l1", "DO/PL l2", "IN/EV l1", "IN/EV l2"} <= flagged


def test_a_change_of_firmware_model_is_significant_whatever_the_bands() -> None:
    verdict = decide(_cal(0, "paper", 0), _cal(0, "bidirectional", 0), ROBOT)
    assert verdict is not None and verdict.significant and "firmware model changes" in verdict.reason


def test_diff_exit_codes_follow_the_verdict(tmp_path: Path) -> None:
    a = _write(tmp_path, "a.toml", _cal(0, "bidirectional", 0))
    b = _write(tmp_path, "b.toml", _cal(0, "bidirectional", 1))
    c = _write(tmp_path, "c.toml", _cal(0, "bidirectional", 1, gain_shift=0.005))
    same = cli("diff", a, b)
    assert same.exit_code == 0, same.output
    assert "verdict: no significant change" in same.stdout and "within repeatability" in same.stdout
    changed = cli("diff", a, c)
    assert changed.exit_code == 1, changed.output
    assert "verdict: SIGNIFICANT change" in changed.stdout
    waived = cli("diff", a, c, "--tolerance-um", "100000")
    assert waived.exit_code == 0 and "waived, exit 0" in waived.stdout
    broken = tmp_path / "broken.toml"
    broken.write_text(a.read_text().replace("confidence = 0.95", "confidence = 1.5"))
    bad = cli("diff", a, broken)
    assert bad.exit_code == 2 and "broken.toml" in bad.stderr and "uncertainty.confidence" in bad.stderr


def test_without_bands_the_tolerance_gate_decides_and_says_so(tmp_path: Path) -> None:
    new = _write(tmp_path, "new.toml", _cal(0, "paper", 0))
    r = cli("diff", DEFAULT_CALIBRATION, new)
    assert r.exit_code == 1 and "the tolerance gate decides" in r.stdout and "verdict:" not in r.stdout
    assert cli("diff", DEFAULT_CALIBRATION, new, "--tolerance-um", "1e6").exit_code == 0
