"""The C API is defined once (parr_codegen/api.py): the design, the header, the backends, the references and
the runners all follow it, and no hand-written runner names a function of it."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from parr_codegen import api
from parr_codegen.api import Family, Function, State, Status
from parr_codegen.codegen import lowering
from parr_codegen.codegen.float_backend import FLOAT32, FLOAT64
from parr_codegen.codegen.generate import generate
from parr_codegen.kinematics.reference import function_lengths
from parr_codegen.target import dispatch

REPO = Path(__file__).resolve().parent.parent
RUNNERS = (REPO / "tests" / "c" / "host_runner.c", REPO / "parr_codegen" / "target" / "c" / "golden_runner.c")


def test_every_family_has_a_lowering_a_float_baseline_and_a_reference(robot, cal):
    for fn in api.FUNCTIONS:
        assert fn.family in lowering.LOWERINGS, fn.name
        assert fn.family in FLOAT32.families and fn.family in FLOAT64.families, fn.name
        out = function_lengths(fn, robot, cal, *(np.zeros(1) for _ in fn.angles))
        assert out.shape == (1, 2)
    # the rates family is lowered by its own module (codegen/jacobian.py), outside the len[2] lowerings
    assert set(lowering.LOWERINGS) == set(Family) - {f.family for f in api.RATES} == FLOAT32.families


def test_design_lowers_the_api_in_its_order(lowered):
    assert [f.name for f in lowered.functions] == [f.name for f in api.FUNCTIONS]
    assert all(f.api is api.function(f.name) for f in lowered.functions)


def test_statuses_are_numbered_in_declaration_order():
    assert [int(s) for s in Status] == list(range(len(Status)))


@pytest.mark.parametrize("numeric", ["fixed", "float64"])
def test_header_declares_exactly_the_api(robot, cal, lowered, numeric):
    header = generate(robot, cal, numeric, lowered=lowered)["parr_kinematics.h"]
    protos = [re.sub(r"\s+", " ", p) for p in re.findall(r"^parr_status_t (parr_\w+\([^;]*\));$", header, flags=re.M)]
    rates = api.RATES
    assert protos == [f.signature for f in (*api.FUNCTIONS, *api.STATEFUL, *rates)]
    enum = re.search(r"typedef enum \{(.*?)\} parr_status_t;", header, flags=re.S).group(1)
    assert re.findall(r"^    (PARR_\w+)", enum, flags=re.M) == [s.c_name for s in Status]
    for fn in (*api.FUNCTIONS, *api.STATEFUL, *rates):
        assert (f"#define {fn.bound_macro} " in header) == (numeric == "fixed"), fn.bound_macro
        for axis in fn.angles:
            assert f"#define {api.limit_macro(axis, 'MIN')} " in header


def test_hand_written_runners_name_no_api_function():
    """They call through the generated dispatch, so a new API function needs no edit of theirs."""
    for path in RUNNERS:
        code = re.sub(r"/\*.*?\*/", " ", path.read_text(), flags=re.S)
        assert '#include "parr_api_dispatch.h"' in code, path
        for fn in api.FUNCTIONS:
            assert not re.search(rf"\b{fn.name}\b", code), f"{path.name} names {fn.name}"


def test_dispatch_calls_every_function_by_its_number():
    text = dispatch.render_dispatch()
    for fn in api.FUNCTIONS:
        args = ", ".join([*(f"args[{i}]" for i in range(len(fn.angles))), "len"])
        assert f"    case {api.function_id(fn.name)}:\n        return (int32_t){fn.name}({args});" in text
    assert f"#define PARR_API_MAX_ANGLES {api.MAX_ANGLES}" in text


def test_a_stateful_function_is_one_entry(monkeypatch):
    """What a function with a caller-owned state looks like in the signature and in the runners' dispatch."""
    track = Function("parr_ik_track", ("alpha", "beta", "gamma"), Family.IK, "doc", "method", calibrated=True,
                     instructions_max=400, state=State("parr_track_t", "t", "parr_track_init"))
    assert track.signature == ("parr_ik_track(parr_track_t *t, int32_t alpha, int32_t beta, int32_t gamma, "
                               "int32_t len[2])")
    assert track.bound_macro == "PARR_ERROR_BOUND_IK_TRACK_NM"
    monkeypatch.setattr(api, "FUNCTIONS", (*api.FUNCTIONS, track))
    text = dispatch.render_dispatch()
    assert "static parr_track_t parr_api_state_parr_ik_track;" in text
    assert "    parr_track_init(&parr_api_state_parr_ik_track);" in text
    assert "return (int32_t)parr_ik_track(&parr_api_state_parr_ik_track, args[0], args[1], args[2], len);" in text
    assert api.function_id("parr_ik_track") == len(api.FUNCTIONS) - 1


def test_unknown_function_is_named_in_the_error():
    with pytest.raises(KeyError, match=re.escape(api.FUNCTIONS[-1].name)):
        api.function("parr_nope")


def test_the_rates_family_is_its_own_entry_kind():
    """parr_jacobian writes a 2 x 3 array, parr_ik_rates takes rates and writes two arrays, parr_joint_torques reads
    an array and writes three torques, not the len[2] call of FUNCTIONS: they are in RATES, never in the len[2]
    paths; their signatures are the ones the firmware calls."""
    jac, rates, torques = api.RATES
    assert jac.signature == "parr_jacobian(int32_t alpha, int32_t beta, int32_t gamma, int32_t jac[2][3])"
    assert jac.bound_macro == "PARR_ERROR_BOUND_JACOBIAN"
    assert rates.signature == ("parr_ik_rates(int32_t alpha, int32_t beta, int32_t gamma, int32_t dalpha, "
                               "int32_t dbeta, int32_t dgamma, int32_t len[2], int32_t rate[2])")
    assert rates.bound_macro == "PARR_ERROR_BOUND_IK_RATES_NM_S"
    assert torques.signature == ("parr_joint_torques(int32_t alpha, int32_t beta, int32_t gamma, const int32_t force[2], "
                                 "int32_t servo_torque, int32_t torque[3])")
    assert torques.bound_macro == "PARR_ERROR_BOUND_JOINT_TORQUES_UNM"
    for f in api.RATES:
        assert f.name not in {g.name for g in (*api.FUNCTIONS, *api.STATEFUL)}
