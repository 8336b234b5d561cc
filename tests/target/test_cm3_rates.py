"""parr_ik_rates cross-compiled for the Cortex-M3 and run in the emulator: bit for bit the model's result at every
call (the outputs untouched where refused), and its instruction count next to parr_ik's."""

from __future__ import annotations

import numpy as np
from jacobian_helpers import random_poses

from parr_codegen.api import Status
from parr_codegen.fixedpoint.model import run_rates
from parr_codegen.target.jacobian_bench import count_ik_rates, rates_args

N = 300


def test_emulated_m3_matches_the_model(emulator, generated_dir, lowered, tmp_path):
    rd = lowered.rate_design("parr_ik_rates")
    poses = random_poses(lowered, N, 21)
    calls = rates_args([tuple(int(a[n]) for a in poses) for n in range(N)], rd.args[0].limit_q * 3)
    count = count_ik_rates(generated_dir, tmp_path, calls)
    args = [np.array([c[k] for c in calls]) for k in range(6)]
    status, out = run_rates(rd, lowered, args)
    assert [r[0] for r in count.results] == status.tolist()
    written = (status == Status.OK) | (status == Status.OVER_LIMIT)
    got = np.array([r[1] for r in count.results])
    assert np.array_equal(got[written], out[written])
    assert count.calls == int(written.sum()) > N // 2 and 0 < count.over_limit < count.calls
    # straight-line code but for the limit test: every written call runs within a few instructions of the mean
    assert count.max - count.mean < 10
    print(f"parr_ik_rates: {count.mean:.0f} instructions per call, parr_ik {count.ik_mean:.0f} "
          f"({count.ratio:.2f}x), code {count.code_bytes} B")



def test_emulated_m3_joint_torques_match_the_model(emulator, generated_dir, lowered, tmp_path):
    """parr_joint_torques on the emulated core: force[2] passed by pointer, torque[3] written, bit for bit the
    model's result; refused calls return parr_ik's statuses (the outputs are not read there)."""
    from parr_codegen.target.jacobian_bench import count_joint_torques
    rd = lowered.rate_design("parr_joint_torques")
    poses = random_poses(lowered, N, 22)
    # each effort uniform up to 4/3 of its limit, as int32 allows (the forces' limit is 98 % of INT32_MAX): the
    # largest products are run on the core, and the calls with an effort beyond its limit are refused
    rng = np.random.default_rng(22)
    spans = [min(a.limit_q * 4 // 3, 2**31 - 1) for a in rd.args]
    efforts = [rng.integers(-s, s, N, endpoint=True) for s in spans]
    calls = [tuple(int(a[n]) for a in poses + efforts) for n in range(N)]
    count = count_joint_torques(generated_dir, tmp_path, calls)
    args = [np.array([c[k] for c in calls]) for k in range(6)]
    status, out = run_rates(rd, lowered, args)
    assert [r[0] for r in count.results] == status.tolist()
    ok = status == Status.OK
    got = np.array([r[1] for r in count.results])
    assert np.array_equal(got[ok], out[ok])
    assert count.calls == int(ok.sum()) > N // 4 and (status == Status.OUT_OF_RANGE).any()
    assert max(abs(c[3]) for c, st in zip(calls, status) if st == Status.OK) > rd.args[0].limit_q * 0.9
    assert count.max - count.mean < 10
    print(f"parr_joint_torques: {count.mean:.0f} instructions per call, parr_ik {count.ik_mean:.0f} "
          f"({count.ratio:.2f}x), code {count.code_bytes} B")
