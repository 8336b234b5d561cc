"""The [uncertainty] table of a calibration file: round trip, and every broken band refused with file, line, key."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from parr_codegen.errors import InputError
from parr_codegen.inputs.calibration import calibration_to_toml, load_calibration
from tests.calibration.uncertainty_helpers import ROBOT, calibrated


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("unc") / "cal.toml"
    path.write_text(calibration_to_toml(calibrated(0, "paper")[2].result.calibration))
    return path


def _band_line(text: str, k: int) -> str:
    return [line for line in text.splitlines() if line.startswith("    { model = ")][k]


def _edited(written: Path, tmp_path: Path, k: int, edit) -> Path:
    text = written.read_text()
    line = _band_line(text, k)
    path = tmp_path / "cal.toml"
    path.write_text(text.replace(line, edit(line), 1))
    return path


def test_round_trip_keeps_every_band(written: Path) -> None:
    cal = load_calibration(written, ROBOT)
    assert cal.uncertainty == calibrated(0, "paper")[2].result.calibration.uncertainty
    assert calibration_to_toml(cal).split("[uncertainty]")[1] == written.read_text().split("[uncertainty]")[1]


CASES = [
    (lambda s: s.replace('name = "DO"', 'name = "XX"'), "band[1].name", "unknown paper band 'XX'"),
    (lambda s: re.sub(r"max_half_width_mm = [0-9.e-]+", "max_half_width_mm = -0.5", s), "band[1].max_half_width_mm",
     "does not match"),
    (lambda s: re.sub(r"se_mm = \[[0-9.e-]+", "se_mm = [-0.01", s), "band[1].se_mm[1]", "a standard error is >= 0"),
    (lambda s: re.sub(r"max_half_width_mm = [0-9.e-]+, ", "", re.sub(r"se_mm = \[[0-9.e-]+", "se_mm = [1000000000.0",
                                                                       s)), "band[1].se_mm[1]", "not below"),
    (lambda s: re.sub(r"grid = \[0.0", "grid = [-29.0", s), "band[1].grid", "leaves the polynomial's domain"),
    (lambda s: s.replace("dof = ", "degrees = "), "band[1]", "unknown key"),
]


@pytest.mark.parametrize("edit, key, words", CASES)
def test_a_broken_band_is_refused_naming_file_line_and_key(written: Path, tmp_path: Path, edit, key: str,
                                                           words: str) -> None:
    path = _edited(written, tmp_path, 0, edit)
    with pytest.raises(InputError) as err:
        load_calibration(path, ROBOT)
    text = str(err.value)
    assert str(path) in text and f"uncertainty.{key}" in text and words in text, text
    line = next(i for i, s in enumerate(path.read_text().splitlines(), 1) if s.startswith("    { model = "))
    assert err.value.line == line


def test_a_band_given_twice_is_refused(written: Path, tmp_path: Path) -> None:
    text = written.read_text()
    first = _band_line(text, 0)
    path = tmp_path / "cal.toml"
    path.write_text(text.replace(first, first + "\n" + first, 1))
    with pytest.raises(InputError, match=r"given twice \(first as uncertainty.band\[1\]\)"):
        load_calibration(path, ROBOT)
