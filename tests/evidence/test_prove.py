"""The evidence pipeline: box partitions, the MISRA verdict, clang builds, and Eva catching a broken range."""

from __future__ import annotations

import dataclasses
import os
import re
import subprocess
from pathlib import Path

import pytest

from parr_codegen import api
from parr_codegen.codegen.generate import design, generate
from parr_codegen.codegen.lowering import FunctionIR, Lowered
from parr_codegen.evidence import boxes, driver, eva, misra
from parr_codegen.fixedpoint.ops import Kind
from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION, load_calibration
from parr_codegen.inputs.robot import DEFAULT_ROBOT, load_robot
from parr_codegen.target.toolchain import WARNINGS

REPO = Path(__file__).resolve().parents[2]
WARN = ["-std=c99", *WARNINGS]
#: each compiler the generated C must build warning-free under: its command, and the predefined macros that show
#: the command is that compiler for that target (and not, say, a gcc that is clang underneath) and those it must lack
COMPILERS = {
    "gcc": (("gcc",), ("__GNUC__",), ("__clang__",)),
    "clang": (("clang",), ("__clang__",), ()),
    "clang-cm3": (("clang", "--target=thumbv7m-none-eabi", "-ffreestanding"), ("__clang__", "__ARM_ARCH_7M__",
                                                                               "__thumb2__"), ()),
}
#: what every generated .c defines: the API functions and the stateful ones' init
API_SYMBOLS = {f.name for f in (*api.FUNCTIONS, *api.STATEFUL, *api.RATES)} | \
    {f.state.init for f in api.STATEFUL if f.state}


@pytest.fixture(scope="module")
def low() -> Lowered:
    return design(load_robot(DEFAULT_ROBOT), load_calibration(DEFAULT_CALIBRATION))


def _write(low: Lowered, tmp_path):
    files = generate(load_robot(DEFAULT_ROBOT), load_calibration(DEFAULT_CALIBRATION), lowered=low)
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    return tmp_path / "parr_kinematics.c"


def test_partitions_cover_int32_exactly(low):
    for fn in low.functions:
        fb = boxes.function_boxes(fn, low)   # check_partition raises on a gap or an overlap
        assert fb.unresolved == 0
        assert fb.count("out of range") == 2 * len(fn.args)


def test_check_partition_detects_a_gap(low):
    fb = boxes.function_boxes(low.function("parr_ik_dopl"), low)
    with pytest.raises(AssertionError, match="cover"):
        boxes.check_partition(dataclasses.replace(fb, boxes=fb.boxes[1:]))


def documented_flags() -> list[str]:
    """The flags README.md promises the generated C is warning-free with."""
    m = re.search(r"warning-free with\s+`([^`]+)`", (REPO / "README.md").read_text(encoding="utf-8"))
    assert m, "README.md no longer says which flags the generated C is warning-free with"
    return m.group(1).split()


def predefined_macros(cmd: list[str]) -> dict[str, str]:
    """The macros the compiler predefines under these flags (`-dM -E` on an empty file)."""
    out = subprocess.run([*cmd, "-dM", "-E", "-x", "c", os.devnull], capture_output=True, text=True, check=True).stdout
    return dict(re.findall(r"^#define (\w+) ?(.*)$", out, re.MULTILINE))


def defined_functions(nm: str, obj: Path) -> set[str]:
    """The global functions an object file defines (nm's T symbols)."""
    out = subprocess.run([nm, "-P", "--defined-only", str(obj)], capture_output=True, text=True, check=True).stdout
    return {f[0] for f in (line.split() for line in out.splitlines()) if len(f) >= 2 and f[1] == "T"}


def check_warning_free(cc: tuple[str, ...], nm: str, src: Path, obj: Path) -> None:
    """Compile src with the warning set: exit 0, not a line on stdout or stderr (no warning, note or message), and
    an object that defines every API function."""
    cmd = [*cc, *WARN, "-O2", "-c", str(src), "-o", str(obj)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout == "" and r.stderr == "", f"$ {' '.join(cmd)}\n{r.stdout}{r.stderr}"
    absent = API_SYMBOLS - defined_functions(nm, obj)
    assert not absent, f"{src.name} under {cc[0]} defines no {sorted(absent)}"


@pytest.mark.parametrize("compiler", COMPILERS)
def test_generated_c_builds_warning_free(low, tmp_path, require, compiler):
    """gcc and clang (host and Cortex-M3), in C99 with every flag the README documents, build it in silence."""
    cc, has, lacks = COMPILERS[compiler]
    nm = require(cc[0], "nm")["nm"]
    assert set(documented_flags()) <= set(WARN), f"README documents {documented_flags()}, the test uses {WARN}"
    macros = predefined_macros([*cc, *WARN])
    assert macros.get("__STDC_VERSION__") == "199901L", "not C99"
    assert all(m in macros for m in has) and not any(m in macros for m in lacks), f"{cc} is not {compiler}"
    check_warning_free(cc, nm, _write(low, tmp_path), tmp_path / "k.o")


@pytest.mark.parametrize("head, tail, caught", [
    ("", "\nint parr_injected(unsigned x);\nint parr_injected(unsigned x) { return x; }\n", "Wsign-conversion"),
    ('#pragma message("injected")\n', "", "pragma message"),   # a note even under -Werror: only stderr shows it
    ("#define parr_ik_dopl parr_injected\n", "", r"defines no \['parr_ik_dopl'\]"),   # clean, but the function is gone
], ids=["warning", "message", "lost-function"])
def test_the_warning_free_check_catches_an_injected_defect(low, tmp_path, require, head, tail, caught):
    """check_warning_free fails on a copy of the generated C with one defect added, and says which."""
    nm = require("gcc", "nm")["nm"]
    src = _write(low, tmp_path)
    src.write_text(head + src.read_text() + tail)
    with pytest.raises(AssertionError, match=caught):
        check_warning_free(("gcc",), nm, src, tmp_path / "k.o")


def test_misra_verdict_needs_a_record_for_every_advisory_finding():
    devs = misra.deviations()
    adv = misra.Finding("parr_kinematics.c", 1, "15.5", "Advisory", "")
    req = misra.Finding("parr_kinematics.c", 1, "10.1", "Required", "")
    other = misra.Finding("main.c", 1, "15.5", "Advisory", "")
    failing, deviated = misra.verdict([adv, req, other], devs)
    assert failing == [req, other] and deviated == {"15.5": 1}
    assert misra.category("9.1") == "Mandatory" and misra.category("10.1") == "Required"


def test_report_names_each_deviated_rule_by_its_category(tmp_path):
    from parr_codegen.evidence.prove import Evidence, report_text

    devs = misra.deviations()
    ev = Evidence([], [], [], [], {d.rule: 1 for d in devs}, 0.0, tmp_path / "report.md")
    text = report_text(ev, devs, [], tmp_path)
    assert "| 10.1 (Required) |" in text          # the one required rule deviated (parr_asr)
    for d in devs:
        assert f"| {d.rule} ({misra.category(d.rule)}) |" in text


@pytest.mark.usefixtures("cppcheck")
def test_generated_c_has_no_misra_finding_without_record(low, tmp_path):
    src = _write(low, tmp_path)
    failing, _ = misra.verdict(misra.run([src], [tmp_path]), misra.deviations())
    assert failing == []


def _eva(low: Lowered, fn: FunctionIR, tmp_path) -> eva.JobResult:
    src = _write(low, tmp_path)
    (job,) = driver.jobs(low, [boxes.function_boxes(fn, low)])
    drv = tmp_path / "eva_drv.c"
    drv.write_text(job.driver)
    return eva.run_job(job.name, fn.name, [drv, src, f"-cpp-extra-args=-I{tmp_path}"], len(job.boxes),
                       tmp_path / "drv.log")


@pytest.mark.usefixtures("frama_c")
def test_eva_proves_parr_ik_dopl(low, tmp_path):
    res = _eva(low, low.function("parr_ik_dopl"), tmp_path)
    assert res.proven, res.alarms + res.unproven
    assert res.properties["Assertions"][0] > 40


@pytest.mark.usefixtures("frama_c")
def test_eva_catches_a_constant_that_overflows(low, tmp_path):
    """A lowering bug: one Horner constant 4x too large while its claimed range stays: Eva must object."""
    fn = low.function("parr_ik_dopl")
    piece = fn.pieces[1]
    k = next(i for i, op in enumerate(piece.ops) if op.kind is Kind.MULC)
    ops = list(piece.ops)
    ops[k] = dataclasses.replace(ops[k], const=ops[k].const * 4)
    bad_fn = dataclasses.replace(fn, pieces=(fn.pieces[0], dataclasses.replace(piece, ops=tuple(ops)), *fn.pieces[2:]))
    bad = dataclasses.replace(low, functions=tuple(bad_fn if f.name == fn.name else f for f in low.functions))
    with pytest.raises(OverflowError, match="outside its claimed range"):
        boxes.function_boxes(bad_fn, bad)    # the box search already sees it
    one_box = boxes.FunctionBoxes(fn.name, fn.args, tuple(boxes.out_of_range_boxes(bad_fn, bad)) + tuple(
        boxes.Box((p.lo_q,), (p.hi_q,), p.label) for p in bad_fn.pieces), 0)
    src = _write(bad, tmp_path)
    (job,) = driver.jobs(bad, [one_box])
    (tmp_path / "eva_drv.c").write_text(job.driver)
    res = eva.run_job(job.name, fn.name, [tmp_path / "eva_drv.c", src, f"-cpp-extra-args=-I{tmp_path}"],
                      len(job.boxes), tmp_path / "drv.log")
    assert not res.proven
    assert any(ops[k].name in u.text for u in res.unproven + res.alarms)


@pytest.mark.usefixtures("frama_c")
def test_eva_catches_a_removed_range_check(low, tmp_path):
    """The C without parr_ik_dopl's MAW check: every int32 reaches the polynomial, and Eva must object."""
    src = _write(low, tmp_path)
    text = src.read_text()
    check = "    if ((alpha < PARR_ALPHA_MIN) || (alpha > PARR_ALPHA_MAX)) {\n        return PARR_OUT_OF_RANGE;\n    }\n"
    start = text.index("parr_status_t parr_ik_dopl(")
    assert check in text[start:]
    src.write_text(text[:start] + text[start:].replace(check, "", 1))
    fn = low.function("parr_ik_dopl")
    (job,) = driver.jobs(low, [boxes.function_boxes(fn, low)])
    (tmp_path / "eva_drv.c").write_text(job.driver)
    res = eva.run_job(job.name, fn.name, [tmp_path / "eva_drv.c", src, f"-cpp-extra-args=-I{tmp_path}"],
                      len(job.boxes), tmp_path / "drv.log")
    assert not res.proven
    assert any("overflow" in a.text for a in res.alarms)


def test_a_stateful_function_is_refused_not_half_proven(low):
    from parr_codegen import api

    fn = low.function("parr_ik_dopl")
    stateful = dataclasses.replace(fn, api=dataclasses.replace(fn.api, state=api.State("parr_track_t", "t", "parr_track_init")))
    with pytest.raises(boxes.StateNotCovered, match="reachable state"):
        boxes.function_boxes(stateful, low)
