"""The report: the PNGs are made, and every number in index.html is the calibration file's own."""

from __future__ import annotations

import tomllib
from html.parser import HTMLParser
from pathlib import Path

import pytest

from parr_codegen.calibration.fitting.calibrate import calibrate, header_comment
from parr_codegen.calibration.measurements import read_measurements
from parr_codegen.calibration.checking.report import build_calibration_report, build_validation_report
from parr_codegen.calibration.virtual.simulate import DEFAULT_PASSES, make_robot, measure, to_csv
from parr_codegen.calibration.checking.validate import validate
from parr_codegen.inputs.calibration import calibration_to_toml, load_calibration
from parr_codegen.inputs.robot import load_robot
from parr_codegen.kinematics.workspace import analyse

ROBOT = load_robot()
CAL_PNGS = {"error_alpha.png", "error_beta_l1.png", "error_beta_l2.png", "fit_DO.png", "fit_PL.png", "fit_IN_l1.png",
            "fit_EV_l1.png", "fit_IN_l2.png", "fit_EV_l2.png"}
VAL_PNGS = {"validation_DO.png", "validation_PL.png", "validation_IN.png", "validation_EV.png", "validation_mean.png"}


class Cells(HTMLParser):
    """Collects each numeric <td data-value> with the attributes of its enclosing tables and rows (outer first)."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: list[dict[str, str]] = []
        self.rows: list[dict[str, str]] = []
        self.cells: list[dict[str, object]] = []
        self._open: dict[str, object] | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        if tag == "table":
            self.tables.append(a)
        elif tag == "tr":
            self.rows.append(a)
        elif tag == "td" and "data-value" in a:
            row = {k: v for r in self.rows for k, v in r.items()}
            self._open = {"value": a["data-value"], "text": "", "row": row, "tables": [dict(t) for t in self.tables]}

    def handle_data(self, data: str) -> None:
        if self._open is not None:
            self._open["text"] = str(self._open["text"]) + data

    def handle_endtag(self, tag: str) -> None:
        if tag == "td" and self._open is not None:
            self.cells.append(self._open)
            self._open = None
        elif tag == "table":
            self.tables.pop()
        elif tag == "tr":
            self.rows.pop()


def cells_of(html: str) -> list[dict[str, object]]:
    parser = Cells()
    parser.feed(html)
    return parser.cells


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory: pytest.TempPathFactory) -> tuple:
    """Simulated data -> calibration written to disk -> reloaded (as the CLI does)."""
    tmp = tmp_path_factory.mktemp("report")
    sim = make_robot(ROBOT, 0)
    csv_path = tmp / "sim.csv"
    csv_path.write_text(to_csv(sim, measure(sim), DEFAULT_PASSES), encoding="utf-8")
    meas = read_measurements(csv_path, ROBOT)
    result = calibrate(meas, ROBOT)
    cal_path = tmp / "calibration.toml"
    cal_path.write_text(calibration_to_toml(result.calibration, header_comment(meas)), encoding="utf-8")
    return cal_path, load_calibration(cal_path), result, meas


def write(folder: Path, files: dict) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for name, content in files.items():
        (folder / name).write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))


def test_calibration_report_files_exist_and_are_pngs(calibrated, tmp_path: Path) -> None:
    _, cal, result, _ = calibrated
    files = build_calibration_report(cal, result.fits)
    write(tmp_path, files)
    assert set(files) == CAL_PNGS | {"index.html"}
    for name in CAL_PNGS:
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    html = (tmp_path / "index.html").read_text(encoding="utf-8")
    for name in CAL_PNGS:
        assert f'src="{name}"' in html


def test_html_numbers_equal_the_calibration_files(calibrated) -> None:
    cal_path, cal, result, _ = calibrated
    doc = tomllib.loads(cal_path.read_text(encoding="utf-8"))        # read independently of load_calibration
    html = build_calibration_report(cal, result.fits)["index.html"]
    cells = cells_of(html)
    # coefficients and domains: exact, shown in full
    for poly in doc["polynomial"]:
        row = [c for c in cells if c["row"].get("data-motion") == poly["motion"] and c["row"].get("data-branch") == poly["branch"]]
        expected = poly["coefficients"] + poly["domain_deg"]
        assert [float(c["value"]) for c in row] == expected
        assert [c["text"] for c in row] == [repr(x) for x in expected]
    # Tables 2-7: every candidate's statistics, exact in data-value and rounded as printed
    stats = [c for c in cells if any("data-unit" in t for t in c["tables"])]
    assert len(stats) == 6 * 5 * 5
    units = {"DO l1+l2": ("DO", "l1"), "PL l1+l2": ("PL", "l1"), "IN l1": ("IN", "l1"), "EV l1": ("EV", "l1"),
             "IN l2": ("IN", "l2"), "EV l2": ("EV", "l2")}
    keys = {"Var": ("var", 4), "Std": ("std", 4), "R^2": ("r2", 4), "LOOCV RMSE": ("loocv_rmse", 4), "BIC": ("bic", 2)}
    for unit, (motion, branch) in units.items():
        poly = next(p for p in doc["polynomial"] if p["motion"] == motion and p["branch"] == branch)
        for stat, (key, digits) in keys.items():
            got = [c for c in stats if c["tables"][-1]["data-unit"] == unit and c["row"].get("data-stat") == stat]
            want = [cand[key] for cand in poly["fit"]["candidates"]]
            assert [float(c["value"]) for c in got] == want
            assert [c["text"] for c in got] == [f"{w:.{digits}f}" for w in want]
    # the steps at zero
    steps = doc["source"]["steps_at_zero_mm"]
    step_cells = [c for c in cells if any(t.get("id") == "steps" for t in c["tables"])]
    assert sorted(float(c["value"]) for c in step_cells) == sorted(steps.values())


def test_validation_report(calibrated, tmp_path: Path) -> None:
    _, cal, _, meas = calibrated
    results = validate(meas, ROBOT, cal)
    files = build_validation_report(cal, results, meas)
    write(tmp_path, files)
    assert set(files) == VAL_PNGS | {"index.html"}
    for name in VAL_PNGS:
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    cells = cells_of(files["index.html"])
    summary = [c for c in cells if any(t.get("id") == "validation-summary" for t in c["tables"])]
    expected = []
    for r in results:
        expected += [r.mean_abs_no, r.mean_abs_yes, r.reduction_pct]
    assert [float(c["value"]) for c in summary][:len(expected)] == expected


def test_validation_report_names_the_validated_file_and_the_calibration(calibrated, tmp_path: Path) -> None:
    """The report says which data it validated (not only the file the calibration was fitted from)."""
    cal_path, cal, _, _ = calibrated
    other = tmp_path / "check.csv"
    sim = make_robot(ROBOT, 0)
    other.write_text(to_csv(sim, measure(sim, 1, run=1), 1, run=1), encoding="utf-8")
    data = read_measurements(other, ROBOT)
    html = build_validation_report(cal, validate(data, ROBOT, cal), data)["index.html"]
    table = html.split('<table id="validated-files">')[1].split("</table>")[0]
    rows = table.split("<tr>")[2:]
    assert "check.csv" in rows[0] and data.sha256 in rows[0] and f"{len(data)} rows" in rows[0]
    assert cal_path.name in rows[1] and cal.sha256 in rows[1] and "fitted from sim.csv" in rows[1]
    assert 'id="validated-files"' not in build_calibration_report(cal, calibrated[2].fits)["index.html"]


def test_calibration_report_shows_the_reachable_workspace(calibrated, tmp_path: Path) -> None:
    """With the robot: its reachable share, each axis's interval (exact ends in data-value) and the (alpha, beta)
    picture at three gamma slices; the same inputs give the same bytes."""
    _, cal, result, _ = calibrated
    files = build_calibration_report(cal, result.fits, robot=ROBOT)
    assert set(files) == CAL_PNGS | {"index.html", "workspace_alpha_beta.png"}
    assert files["workspace_alpha_beta.png"][:8] == b"\x89PNG\r\n\x1a\n"
    html = files["index.html"]
    assert 'src="workspace_alpha_beta.png"' in html and "gamma = -36, 0, 36 deg" in html
    ws = analyse(ROBOT)
    cells = cells_of(html)
    share = [c for c in cells if any(t.get("id") == "workspace-fraction" for t in c["tables"])]
    assert float(share[0]["value"]) == 100 * ws.fraction.fraction and share[0]["text"] == "79.30"
    assert [float(c["value"]) for c in share[2:]] == [100 * ws.fraction.coarse, 100 * ws.fraction.lower,
                                                       100 * ws.fraction.upper]
    for reach in ws.axes:
        row = [c for c in cells if c["row"].get("data-axis") == reach.axis]
        assert [float(c["value"]) for c in row] == [*reach.maw, *reach.ends, *reach.legs_mm, *reach.stroke_mm]
    assert html.count("the whole MAW interval") == 3
    assert "midpoint rule on 300 x 176 x 288 cells" in html
    again = build_calibration_report(cal, result.fits, robot=ROBOT)
    assert again["workspace_alpha_beta.png"] == files["workspace_alpha_beta.png"] and again["index.html"] == html


def test_calibration_report_shows_the_isokinetic_speeds_and_the_conditioning(calibrated) -> None:
    from parr_codegen.kinematics import conditioning, isokinetic

    _, cal, result, _ = calibrated
    html = build_calibration_report(cal, result.fits, robot=ROBOT)["index.html"]
    cells = cells_of(html)
    for s in isokinetic.speeds(ROBOT):
        row = [c for c in cells if c["row"].get("data-motion") == s.motion]
        assert [float(c["value"]) for c in row] == [s.at_reference_mm_s, s.allowed_deg_s, *s.worst_pose]
    bound = [c for c in cells if any(t.get("id") == "workspace-conditioning" for t in c["tables"])]
    assert float(bound[0]["value"]) == conditioning.cached(ROBOT).bound and bound[0]["text"] == "3.6411"


def test_a_robot_without_leg_length_gets_a_sentence_not_a_failure(calibrated) -> None:
    from dataclasses import replace

    from parr_codegen.calibration.checking.report_workspace import section

    _, cal, result, _ = calibrated
    bare = replace(ROBOT, actuator=replace(ROBOT.actuator, leg_length_mm=None))
    pngs, context = section(bare)
    assert pngs == {} and "has no actuator.leg_length_mm" in context["missing"]
    html = build_calibration_report(cal, result.fits, robot=bare)["index.html"]
    assert 'id="workspace-missing"' in html and "the reachable workspace is unknown" in html
    assert "workspace_alpha_beta.png" not in html


def test_report_is_deterministic(calibrated) -> None:
    _, cal, result, _ = calibrated
    assert build_calibration_report(cal, result.fits) == build_calibration_report(cal, result.fits)


def test_validation_report_of_the_bundled_calibration_shows_table8_rows(tmp_path: Path) -> None:
    """The paper's calibration has no candidate statistics: the report still shows its polynomials and Table 8."""
    csv_path = tmp_path / "v.csv"
    csv_path.write_text("motion,alpha_deg,beta_deg,l1_stroke_mm,l2_stroke_mm\nDO,0.748,0,1.875,1.875\n"
                        "DO,14.481,0,28.125,28.125\n", encoding="utf-8")
    cal = load_calibration()
    data = read_measurements(csv_path, ROBOT)
    results = validate(data, ROBOT, cal)
    cells = cells_of(build_validation_report(cal, results, data)["index.html"])
    rows = [c for c in cells if any(t.get("class") == "validation" for t in c["tables"])]
    first = [float(c["value"]) for c in rows[:6]]             # theta, commanded, l_no, l_yes, err_no, err_yes
    r = results[0]
    assert first == [r.theta_deg[0], r.commanded[0], r.l_no[0], r.l_yes[0], r.err_no[0], r.err_yes[0]]
    assert [c["text"] for c in rows[:6]] == [f"{v:.4f}" for v in first]
    assert [round(float(c["text"]), 3) for c in rows[2:4]] == [1.423, 1.974]      # as Table 8 prints them
