"""The firmware stub boots on QEMU's STM32 board model (-M stm32vldiscovery, an STM32F100) and reports over
semihosting: the 1 kHz loop runs at its rate, serves every tick, and the exercise crosses neutral with no fault.

QEMU runs with -icount (one instruction per 2^5 ns of emulated time, idle time skipped), so every run prints the
same bytes, in a fraction of a second.
"""

from __future__ import annotations

import ctypes
import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

from parr_codegen.target.build import FIRMWARE_DIR
from parr_codegen.target.elfinfo import function_symbols
from parr_codegen.target.stub import (
    EXIT_DONE,
    EXIT_EXCEPTION,
    EXIT_EXERCISE_FAULT,
    EXIT_EXERCISE_STOPPED,
    QEMU_BOARD,
    QEMU_CORE_CLOCK_HZ,
    QEMU_ICOUNT_SHIFT,
    SelftestRun,
    make_command,
    make_stub,
    run_selftest,
)
from parr_codegen.target.toolchain import cross_compile, cross_link

from .exercise_host import HostExercise

TICK_HZ = 1000
N_TICKS = 5000  # 5 emulated seconds: home -> +12 deg -> -10 deg -> back over neutral (exercise.h defaults)
QEMU_DEFS = (f"CORE_CLOCK_HZ={QEMU_CORE_CLOCK_HZ}u",)
#: instructions a probe period spends outside the 4-instruction spin loop: SysTick_Handler (5), the exception
#: return into the loop, and the probe's own loop bookkeeping and call (about 10 in all as built today)
PROBE_OVERHEAD_MAX = 64


@dataclass(frozen=True)
class Booted:
    elf: Path
    run: SelftestRun


def _boot(build: Path, gen: Path, defs: tuple[str, ...] = QEMU_DEFS, ticks: int = N_TICKS) -> Booted:
    stub = make_stub(build, gen, board=QEMU_BOARD, defs=defs, selftest_ticks=ticks)
    return Booted(stub.elf, run_selftest(stub.elf, build / "qemu.log"))


@pytest.fixture(scope="module")
def booted(qemu: str, committed_gen: Path, tmp_path_factory: pytest.TempPathFactory) -> Booted:
    return _boot(tmp_path_factory.mktemp("stub_qemu"), committed_gen)


def test_boots_runs_and_exits_0_touching_only_modelled_hardware(booted: Booted) -> None:
    run = booted.run
    assert run.returncode == EXIT_DONE, run.stdout
    assert not run.all("FAULT")
    assert [line.word for line in run.lines][:2] == ["SYSTICK", "RATE"]
    assert [line.word for line in run.lines][-2:] == ["STATE", "FEED"]
    # QEMU logs every access to a peripheral it does not model (-d unimp) and every guest error: none
    assert run.log == "", run.log


def test_systick_is_set_for_1khz_of_the_models_clock(booted: Booted) -> None:
    """Reload = 24 MHz / 1 kHz - 1 on the core clock, interrupt on. QEMU publishes its clock tree in SYST_CALIB:
    TENMS + 1 reference-clock periods make 10 ms, and an STM32F1's SysTick reference is the core clock / 8."""
    st = booted.run.one("SYSTICK")
    assert st["core_clock_hz"] == QEMU_CORE_CLOCK_HZ and st["tick_hz"] == TICK_HZ
    assert st["rvr"] == QEMU_CORE_CLOCK_HZ // TICK_HZ - 1
    assert st["csr"] & 0b111 == 0b111  # enable, interrupt, core clock
    tenms = st["calib"] & 0xFFFFFF
    assert (tenms + 1) * 100 * 8 == QEMU_CORE_CLOCK_HZ


def test_tick_period_against_the_instruction_clock(booted: Booted) -> None:
    """The SysTick period measured by busy-waiting: under -icount an instruction takes exactly 2^shift ns of
    emulated time, so spins * 4 instructions (+ the probe's small overhead) make one period per tick."""
    rate = booted.run.one("RATE")
    per_period = 10**9 // TICK_HZ >> QEMU_ICOUNT_SHIFT  # 31 250 instructions in 1 ms
    spun = rate["spins"] * rate["spin_instructions"]
    k = rate["ticks"]
    assert k >= 4
    assert k * (per_period - PROBE_OVERHEAD_MAX) <= spun <= k * per_period, (spun, k * per_period)
    ticks_per_s = k * 10**9 / (spun << QEMU_ICOUNT_SHIFT)
    print(f"SysTick: {ticks_per_s:.2f} ticks per emulated second (spin loop only; {k} periods, "
          f"{k * per_period - spun} instructions outside it)")


def test_loop_serves_every_tick_in_time(booted: Booted) -> None:
    done = booted.run.one("DONE")
    assert done["control_ticks"] == N_TICKS
    assert done["systick_ticks"] == done["start_tick"] + done["control_ticks"]  # one exercise step per interrupt
    assert done["backlog_max"] == 0  # each step finished before the next tick came


def test_each_tick_computes_within_a_tenth_of_a_72_mhz_tick(booted: Booted) -> None:
    """The self-test times each tick's computation by SysTick (core clock periods of the model's time, -icount:
    32 ns an instruction) and fails the run above 7200, 10 % of a 1 kHz tick at 72 MHz. Here: the cycles of
    QEMU's 24 MHz clock, about 0.77 an instruction; the emulator's Cortex-M3 cycle model gives the real core's
    (tests/target/test_cm3_firmware.py)."""
    tick = booted.run.one("TICK")
    assert tick["budget"] == 7200
    assert 0 < tick["cycles_mean"] <= tick["cycles_max"] <= tick["budget"]
    print(f"QEMU: a tick's computation takes {tick['cycles_max']} core clock periods at most "
          f"({tick['cycles_mean']} on average)")


def _fields(ex: ctypes.Structure) -> dict[str, int]:
    return {"alpha": ex.alpha, "l1": ex.len[0], "l2": ex.len[1], "p1": ex.pulses[0], "p2": ex.pulses[1]}


def test_exercise_crosses_neutral_like_on_the_host(booted: Booted, exercise_lib: HostExercise) -> None:
    """The crossings of alpha = 0 that the board reports are the host run's, bit for bit, and so is the final
    state; the lengths step by the DO/PL difference at 0 (about 1 mm) and by nothing more."""
    run = booted.run
    host = exercise_lib.start()
    by_tick = {0: _fields(host)}
    for k in range(1, N_TICKS + 1):
        exercise_lib.tick(host)
        by_tick[k] = _fields(host)
    froms, tos = run.all("CROSS_FROM"), run.all("CROSS_TO")
    assert len(froms) == len(tos) == host.neutral_crossings == 2
    one_mm = 1 << exercise_lib.consts["LENGTH_FRAC_BITS"]
    for a, b in zip(froms, tos):
        assert b["tick"] == a["tick"] + 1
        assert {k: v for k, v in a.items() if k != "tick"} == by_tick[a["tick"]]
        assert {k: v for k, v in b.items() if k != "tick"} == by_tick[b["tick"]]
        assert (a["alpha"] >= 0) != (b["alpha"] >= 0)
        for leg in ("l1", "l2"):
            step_mm = (b[leg] - a[leg]) / one_mm
            assert 0.5 < abs(step_mm) < 1.5, step_mm  # the paper's DO and PL corrections differ by ~1 mm at 0
    assert froms[0]["alpha"] >= 0 > froms[1]["alpha"]  # down through neutral, then back up
    state = run.one("STATE")
    assert state == {**_fields(host), "direction": host.direction, "remainder": host.remainder,
                     "status": host.status, "servo": host.servo,
                     "outside_calibration_ticks": host.outside_calibration_ticks,
                     "neutral_crossings": host.neutral_crossings, "fault": 0, "stopped": 0}


def test_run_is_deterministic(booted: Booted, tmp_path: Path) -> None:
    again = run_selftest(booted.elf, tmp_path / "qemu.log")
    assert again.stdout == booted.run.stdout


def test_exercise_fault_exits_1(qemu: str, committed_gen: Path, tmp_path: Path) -> None:
    """An exercise end beyond the MAW: parr_ik_track refuses it, the set-points freeze, the self-test says so."""
    booted = _boot(tmp_path, committed_gen, (*QEMU_DEFS, "EXERCISE_HIGH_MDEG=40000"))
    assert booted.run.returncode == EXIT_EXERCISE_FAULT, booted.run.stdout
    state = booted.run.one("STATE")
    assert state["fault"] == 1 and state["status"] == 1  # PARR_OUT_OF_RANGE
    assert booted.run.one("DONE")["control_ticks"] < N_TICKS


def test_an_exercise_too_fast_for_the_legs_stops_before_it_sends(qemu: str, committed_gen: Path,
                                                                  tmp_path: Path) -> None:
    """DO/PL at 20 deg/s: a leg would move at about 38 mm/s at home, past actuator.max_speed_mm_s = 30 (the
    bundled robot allows 15.76 deg/s in DO/PL). parr_ik_rates returns PARR_OVER_LIMIT at the first command, and
    the exercise stops there with the set-points at home: nothing was sent."""
    booted = _boot(tmp_path, committed_gen, (*QEMU_DEFS, "EXERCISE_SPEED_MDEG_S=20000"))
    run = booted.run
    assert run.returncode == EXIT_EXERCISE_STOPPED, run.stdout
    state, feed = run.one("STATE"), run.one("FEED")
    assert state["status"] == 4 and state["stopped"] == 1 and state["fault"] == 0   # PARR_OVER_LIMIT
    assert feed["over_speed"] == 1 and feed["v1"] == feed["v2"] == 0
    assert state["alpha"] == 0 and state["p1"] == state["p2"] and run.one("DONE")["control_ticks"] == 1


def test_exercise_into_the_reach_boundary_stops_and_holds(qemu: str, host_gcc: str, committed_gen: Path,
                                                           tmp_path: Path) -> None:
    """DO/PL at gamma = 30 deg towards +28 deg: past about +25.4 deg a leg would leave actuator.leg_length_mm.
    parr_ik_track returns PARR_OUT_OF_REACH there, the exercise stops holding the last command it sent (no
    fault, no exception), and the board's held command is the host run's last accepted one, bit for bit."""
    defs = ("EXERCISE_GAMMA_MDEG=30000", "EXERCISE_HIGH_MDEG=28000")
    booted = _boot(tmp_path, committed_gen, (*QEMU_DEFS, *defs))
    run = booted.run
    assert run.returncode == EXIT_EXERCISE_STOPPED, run.stdout
    assert not run.all("FAULT")
    state, held = run.one("STATE"), run.one("HELD")
    assert state["status"] == 3 and state["stopped"] == 1 and state["fault"] == 0   # PARR_OUT_OF_REACH
    assert 25.3 < state["alpha"] / 2**16 < 25.5 and run.one("DONE")["control_ticks"] < N_TICKS
    # the host reference with the same defines: tick until the exercise stops
    lib = HostExercise.build(tmp_path / "host", committed_gen, defs, cc=host_gcc)
    host = lib.start()
    accepted = _fields(host)
    while not host.stopped:
        lib.tick(host)
        if not host.stopped:
            accepted = _fields(host)
    assert {k: held[k] for k in ("l1", "l2", "p1", "p2")} == {k: accepted[k] for k in ("l1", "l2", "p1", "p2")}
    assert held["alpha"] == host.alpha and host.status == 3


UDF_MAIN = """int main(void);
int main(void)
{
    __asm__ volatile("udf #0");
    return 0;
}
"""


def test_fault_exception_is_reported_and_exits_3(qemu: str, tmp_path: Path) -> None:
    """The report's fault path works (so "no FAULT line" above means something): an undefined instruction
    escalates to HardFault, whose handler names the exception and the faulting pc."""
    (tmp_path / "udf.c").write_text(UDF_MAIN)
    objs = []
    for src in (FIRMWARE_DIR / "startup.c", FIRMWARE_DIR / "selftest.c", tmp_path / "udf.c"):
        objs.append(tmp_path / (src.stem + ".o"))
        cross_compile(src, objs[-1], [FIRMWARE_DIR / "generated", FIRMWARE_DIR], ["-DSTUB_SELFTEST_TICKS=1u"])
    elf = tmp_path / "udf.elf"
    cross_link(objs, elf, ["-nostdlib", f"-L{FIRMWARE_DIR}", "-T", str(FIRMWARE_DIR / f"{QEMU_BOARD}.ld")])
    run = run_selftest(elf, tmp_path / "qemu.log")
    assert run.returncode == EXIT_EXCEPTION, run.stdout
    fault = run.one("FAULT")
    assert fault["exception"] == 3  # HardFault (UsageFault is not enabled, so it escalates)
    main_at, _ = function_symbols(elf)["main"]
    assert main_at <= fault["pc"] < main_at + 8
    assert fault["cfsr"] & (1 << 16)  # UNDEFINSTR


def test_make_qemu_target(qemu: str, committed_gen: Path, tmp_path: Path) -> None:
    """`make qemu`, the README's command, builds the self-test, runs it on the board model and exits 0."""
    proc = subprocess.run(make_command(tmp_path, committed_gen, target="qemu"), capture_output=True, text=True, check=False,
                          timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert re.search(r"^DONE control_ticks=5000 .*backlog_max=0$", proc.stdout, re.MULTILINE), proc.stdout
