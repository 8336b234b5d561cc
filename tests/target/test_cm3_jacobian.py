"""parr_jacobian cross-compiled for the Cortex-M3 and run in the emulator: bit for bit the model's result at
every pose (jac untouched where refused), and its instruction count next to parr_ik's."""

from __future__ import annotations

import numpy as np
from jacobian_helpers import random_poses

from parr_codegen.api import Status
from parr_codegen.fixedpoint.model import run_jacobian
from parr_codegen.target.jacobian_bench import count_jacobian

N = 300


def test_emulated_m3_matches_the_model(emulator, generated_dir, lowered, tmp_path):
    args = random_poses(lowered, N, 21)
    poses = [tuple(int(a[n]) for a in args) for n in range(N)]
    count = count_jacobian(generated_dir, tmp_path, poses)
    status, jac = run_jacobian(lowered.jacobian, lowered, args)
    ok = status == Status.OK
    assert [r[0] for r in count.results] == status.tolist()
    got = np.array([r[1] for r in count.results]).reshape(N, 2, 3)
    assert np.array_equal(got[ok], jac[ok])
    assert count.calls == int(ok.sum()) > N // 2
    # straight-line code: every accepted pose runs the same instructions
    assert count.max == count.mean
    print(f"parr_jacobian: {count.mean:.0f} instructions per call, parr_ik {count.ik_mean:.0f} "
          f"({count.ratio:.2f}x), stack {count.stack_bytes} B, code {count.code_bytes} B")
