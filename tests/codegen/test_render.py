"""Rendering: banner and provenance, version gate, determinism, float baselines."""

from __future__ import annotations

import re
import subprocess

import numpy as np
import pytest
from conftest import HOST_CFLAGS, PRIOR, build_host
from reach_helpers import assert_reach_exact

from parr_codegen import __version__, api
from parr_codegen.api import Status
from parr_codegen.codegen.generate import generate
from parr_codegen.kinematics.reference import function_lengths


def test_banner_says_where_the_files_come_from(generated_dir, robot, cal):
    for name in ("parr_kinematics.h", "parr_kinematics.c"):
        head = (generated_dir / name).read_text().split("*/", 1)[0]
        assert f"parr-codegen {__version__}" in head and "DO NOT EDIT" in head
        assert robot.sha256 in head and cal.sha256 in head and "numeric backend: fixed" in head
        assert not re.search(r"\d{4}-\d\d-\d\d|/work/|/home/|/tmp/", head)   # no dates, no paths


@pytest.mark.parametrize("model", ["paper", "actuator"])
@pytest.mark.parametrize("numeric", ["fixed", "float64"])
def test_generated_files_are_ascii_with_wrapped_prose(robot, cal, numeric, model):
    """Plain ASCII (any embedded toolchain, any editor's encoding); prose comments wrapped. Only statements and
    table rows, whose aligned comment columns hold a format, range and error each, and ACSL clauses run long."""
    from track_helpers import actuator_calibration

    calibration = actuator_calibration(cal, "mild") if model == "actuator" else cal
    for name, text in generate(robot, calibration, numeric=numeric).items():
        assert text.isascii(), f"{name}: {[c for c in text if not c.isascii()][:5]}"
        for n, line in enumerate(text.splitlines(), 1):
            code = line.lstrip().startswith(("const ", "@", "//@", "{ INT32_C(", "{ /*")) or "; /*" in line
            assert code or len(line) <= 130, f"{name}:{n}: {len(line)} characters"


def test_generate_is_deterministic(robot, cal, lowered):
    assert generate(robot, cal, lowered=lowered) == generate(robot, cal)


def test_source_refuses_a_header_of_another_generation(generated_dir, tmp_path):
    h = (generated_dir / "parr_kinematics.h").read_text()
    h2 = re.sub(r"#define PARR_GENERATION_ID 0x[0-9a-f]+u", "#define PARR_GENERATION_ID 0x00000000u", h)
    assert h2 != h
    (tmp_path / "parr_kinematics.h").write_text(h2)
    (tmp_path / "parr_kinematics.c").write_text((generated_dir / "parr_kinematics.c").read_text())
    r = subprocess.run(["gcc", *HOST_CFLAGS, "-c", str(tmp_path / "parr_kinematics.c"), "-o", str(tmp_path / "x.o")],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "another generation" in r.stderr


def test_calibration_id_in_header(generated_dir, cal):
    assert f"#define PARR_CALIBRATION_ID 0x{cal.content_id():08X}u" in (generated_dir / "parr_kinematics.h").read_text()


@pytest.mark.parametrize("numeric, tol_mm", [("float64", 1e-6), ("float32", 5e-2)])
def test_float_baselines_compile_and_compute(tmp_path, robot, cal, lowered, numeric, tol_mm):
    """The float backends: same API, <math.h>, warning-free; accurate to their precision (no proven bound)."""
    for name, text in generate(robot, cal, numeric, lowered=lowered).items():
        (tmp_path / name).write_text(text)
    assert "#include <math.h>" in (tmp_path / "parr_kinematics.c").read_text()
    header = (tmp_path / "parr_kinematics.h").read_text()
    assert "#define PARR_ERROR_BOUND_UNPROVEN 1" in header and "#define PARR_ERROR_BOUND_NM" not in header
    host = build_host(tmp_path, tmp_path, libs=["-lm"])
    rng = np.random.default_rng(2)
    lq = lowered.limits_q
    for fn in api.FUNCTIONS:
        args = [rng.integers(lq[ax][0], lq[ax][1] + 1, 3000) for ax in fn.angles]
        status, out = host.call(fn.name, args, PRIOR)
        ref = function_lengths(fn, robot, cal, *(a * 2.0**-16 for a in args))
        # the same reach rule as the fixed backend, up to this backend's own precision
        assert_reach_exact(status, out, np.tile(PRIOR, (len(status), 1)), ref, lowered, tol_mm, fn.name,
                           expect_both=fn.name == "parr_ik")
        written = status != Status.OUT_OF_REACH
        assert np.abs(out[written] * 2.0**-20 - ref[written]).max() < tol_mm, fn.name


def test_design_uses_no_blas(robot, cal, monkeypatch, lowered):
    """numpy's dot products run on a CPU-dependent BLAS kernel: the lowering must not depend on one, or the
    generated constants could differ between machines in their last bit."""
    def refuse(*args, **kwargs):
        raise AssertionError("BLAS-backed numpy call in the lowering")
    for name in ("dot", "vdot", "inner", "tensordot", "einsum"):
        monkeypatch.setattr(np, name, refuse)
    monkeypatch.setattr(np.linalg, "lstsq", refuse)
    from parr_codegen.codegen.generate import design
    again = design(robot, cal)
    assert again == lowered


def test_every_integer_constant_of_the_generated_c_fits_int32(robot, cal, lowered):
    """Scan the emitted text itself: every INT32_C(...) and every integer macro lies in int32_t."""
    for numeric in ("fixed", "float32", "float64"):
        for name, text in generate(robot, cal, numeric=numeric).items():
            wrapped = [int(v) for v in re.findall(r"(?<!U)INT32_C\((-?\d+)\)", text)]
            unsigned = [int(v) for v in re.findall(r"UINT32_C\((\d+)\)", text)]   # segment table bases
            assert all(0 <= v < 2**32 for v in unsigned), (numeric, name)
            macros = [int(v) for v in re.findall(r"^#define PARR_\w+ (-?\d+)\b", text, flags=re.M)]
            if name.endswith(".h") or numeric == "fixed":    # the float .c computes in floating point
                assert wrapped, (numeric, name)
            if name.endswith(".h"):
                assert macros, (numeric, name)
            for v in wrapped + macros:
                assert -(2**31) <= v <= 2**31 - 1, (numeric, name, v)


def test_an_out_of_range_constant_is_an_error_not_a_literal():
    from parr_codegen.fixedpoint.ops import c_int
    from parr_codegen.errors import GenerationError
    assert c_int(2**31 - 1) == "INT32_C(2147483647)" and c_int(-(2**31)) == "INT32_MIN"
    with pytest.raises(GenerationError, match="PARR_X = 2147483648 does not fit int32_t"):
        c_int(2**31, "PARR_X")


def test_header_says_when_the_reach_is_assumed(robot, cal, lowered):
    """The bundled window is an assumption (robot.toml: leg_length_assumed = true): the header says so where it
    defines the reach, and says nothing of the kind for a measured one."""
    import dataclasses

    header = generate(robot, cal, lowered=lowered)["parr_kinematics.h"]
    assert robot.actuator.leg_length_assumed and "ASSUMED, not measured" in header
    measured = dataclasses.replace(lowered, reach_assumed=False)
    assert "ASSUMED" not in generate(robot, cal, lowered=measured)["parr_kinematics.h"]
