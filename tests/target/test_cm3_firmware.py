"""firmware_stub/: `make firmware` builds a bootable STM32F103 image; the exercise logic does what it says."""

from __future__ import annotations

import ctypes
import struct
from fractions import Fraction
from pathlib import Path

import pytest

from parr_codegen.target.build import FIRMWARE_DIR
from parr_codegen.target.stub import BOARDS, DEFAULT_BOARD, make_stub

from .exercise_host import PREFIX_FORMAT, HostExercise

BOARD = BOARDS[DEFAULT_BOARD]
FLASH, FLASH_SIZE, RAM_TOP = BOARD.flash_base, BOARD.flash_size, BOARD.ram_top
# exercise.h defaults
LOW_MDEG, HIGH_MDEG, SPEED_MDEG_S, TICK_HZ = -10000, 12000, 10000, 1000


@pytest.fixture(scope="module")
def firmware(arm_gcc: str, committed_gen: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """`make` in firmware_stub/ with the defaults: the STM32F103ZET6, -O2, 8 MHz."""
    stub = make_stub(tmp_path_factory.mktemp("fw"), committed_gen)
    return stub.build, stub.output


def test_make_firmware_builds_elf_and_bin_and_prints_size(firmware: tuple[Path, str]) -> None:
    build, output = firmware
    assert (build / "parr_firmware.elf").is_file() and (build / "parr_firmware.bin").is_file()
    assert "text" in output and "parr_firmware.bin:" in output  # arm-none-eabi-size's table and the .bin size
    assert "warning" not in output.lower()


def test_vector_table_boots(firmware: tuple[Path, str]) -> None:
    """Word 0 is the initial SP (top of SRAM), word 1 Reset_Handler, word 15 the control loop's SysTick_Handler."""
    from parr_codegen.target.elfinfo import function_symbols

    build, _ = firmware
    words = struct.unpack_from("<16I", (build / "parr_firmware.bin").read_bytes())
    syms = function_symbols(build / "parr_firmware.elf")
    assert words[0] == RAM_TOP
    assert words[1] == syms["Reset_Handler"][0] | 1
    assert words[15] == syms["SysTick_Handler"][0] | 1
    assert syms["SysTick_Handler"] != syms["Default_Handler"]  # main.c's handler, not the weak alias
    assert all(FLASH <= w & ~1 < FLASH + FLASH_SIZE for w in words[1:] if w)


def _round_half_away(x: Fraction) -> int:
    n = int(abs(x) + Fraction(1, 2))
    return n if x >= 0 else -n


def test_isokinetic_trajectory_and_pulse_setpoints(exercise_lib: HostExercise) -> None:
    lib, c = exercise_lib.lib, exercise_lib.consts
    one = 1 << c["ANGLE_FRAC_BITS"]
    low, high = LOW_MDEG * one // 1000, HIGH_MDEG * one // 1000  # exact: the defaults are whole degrees
    num, den = SPEED_MDEG_S * one, 1000 * TICK_HZ
    max_pulses = c["STROKE_LENGTH"] // c["STEP_LENGTH"] * c["PULSES_PER_STEP"]
    ex = exercise_lib.start()
    out, dopl = (ctypes.c_int32 * 2)(), (ctypes.c_int32 * 2)()
    track = dict(exercise_lib.struct._fields_)["track"]()  # a second tracking state, stepped in lockstep
    lib.parr_track_init(ctypes.byref(track))
    paper_model = c["TRACK_MODEL_ACTUATOR"] == 0

    def check_setpoints(k: int) -> None:
        # the set-points are the strokes parr_ik_track commands at this angle (beta = gamma = 0), 100 pulses per
        # 1.875 mm, from mid-stroke; with the paper's model those are parr_ik_dopl's lengths
        servo = ctypes.c_int32(0x5A5A5A5A)
        assert lib.parr_ik_track(ctypes.byref(track), ex.alpha, 0, 0, out, ctypes.byref(servo)) == 0
        assert bytes(track) == bytes(ex.track), k
        assert ex.servo == servo.value == 0, k   # the servo's set-point: gamma = 0 (no servo model in this build)
        if paper_model:
            assert lib.parr_ik_dopl(ex.alpha, dopl) == 0 and list(dopl) == list(out), k
        for i in range(2):
            stroke = Fraction(out[i] - c["L0"])
            want = max_pulses // 2 + _round_half_away(stroke * c["PULSES_PER_STEP"] / c["STEP_LENGTH"])
            assert ex.pulses[i] == min(max(want, 0), max_pulses), (k, i)
            assert ex.len[i] == out[i], (k, i)  # the lengths commanded are kept for a debugger and the self-test

    # it starts at home: the first set-points are home plus the calibration's correction at 0 (a few pulses),
    # not a jump to an end of the exercise
    assert ex.alpha == 0 and ex.direction == 1
    check_setpoints(0)
    assert all(abs(p - max_pulses // 2) <= 10 for p in ex.pulses)
    alphas, directions, crossings = [ex.alpha], [ex.direction], 0
    ticks_up = high * den // num             # home to the top: 1.2 s at 10 deg/s
    ticks_span = (high - low) * den // num   # top to bottom: 2.2 s
    for k in range(1, ticks_up + 2 * ticks_span + 300):
        exercise_lib.tick(ex)
        assert not ex.fault and ex.status == 0, (k, ex.status)  # the defaults stay inside the calibration domain
        alphas.append(ex.alpha)
        directions.append(ex.direction)
        crossings += (alphas[-1] >= 0) != (alphas[-2] >= 0)
        if k <= ticks_up:  # no reversal yet: position is exactly floor(k * speed / rate), no drift
            assert ex.alpha == k * num // den
        assert low <= ex.alpha <= high
        check_setpoints(k)
    assert alphas[ticks_up] == high and directions[ticks_up] == -1  # reversed at the top
    assert alphas[ticks_up + ticks_span] == low and directions[ticks_up + ticks_span] == 1  # and at the bottom
    steps = {abs(b - a) for a, b in zip(alphas, alphas[1:])}
    assert steps <= {num // den, num // den + 1}  # constant speed, through the reversal too
    assert ex.neutral_crossings == crossings == 2


STARTUP_PROBE = """#include <stdint.h>
int32_t probe_data[4] = {11, -22, 33, -44};
int32_t probe_bss[16];
int main(void);
int main(void)
{
    return (int)(probe_data[0] + probe_bss[0]);
}
"""


def test_reset_handler_copies_data_and_zeroes_bss(emulator: None, tmp_path: Path) -> None:
    """startup.c + stm32f103zet6.ld, flashed as on the board (RAM full of junk): at main, .data holds its
    initial values and .bss is zero."""
    from parr_codegen.target.counter import RAM_BASE, RAM_SIZE, CortexM3
    from parr_codegen.target.elfinfo import object_symbols
    from parr_codegen.target.toolchain import cross_compile, cross_link

    (tmp_path / "probe.c").write_text(STARTUP_PROBE)
    objs = [tmp_path / "startup.o", tmp_path / "probe.o"]
    cross_compile(FIRMWARE_DIR / "startup.c", objs[0])
    cross_compile(tmp_path / "probe.c", objs[1])
    elf = tmp_path / "probe.elf"
    cross_link(objs, elf, ["--specs=nano.specs", "-nostartfiles", f"-L{FIRMWARE_DIR}",
                           "-T", str(FIRMWARE_DIR / "stm32f103zet6.ld")])
    cpu = CortexM3(elf, as_flashed=True)
    cpu.uc.mem_write(RAM_BASE, b"\xcc" * RAM_SIZE)
    cpu.run_from_reset(FLASH, until="main")
    syms = object_symbols(elf)
    data_at, _ = syms["probe_data"]
    bss_at, bss_size = syms["probe_bss"]
    assert RAM_BASE <= data_at < RAM_BASE + RAM_SIZE and RAM_BASE <= bss_at < RAM_BASE + RAM_SIZE
    assert struct.unpack("<4i", bytes(cpu.uc.mem_read(data_at, 16))) == (11, -22, 33, -44)
    assert bytes(cpu.uc.mem_read(bss_at, bss_size)) == bytes(bss_size)


SYST_CSR, SYST_RVR = 0xE000E010, 0xE000E014


def test_firmware_control_loop_runs_on_the_m3_like_on_the_host(
        firmware: tuple[Path, str], exercise_lib: HostExercise) -> None:
    """The built image itself: from reset it programs SysTick for 1 kHz and, one tick per WFI (the SysTick
    interrupt stood in for by the emulator), computes the same set-points as the exercise on the host."""
    from capstone import CS_ARCH_ARM, CS_MODE_MCLASS, CS_MODE_THUMB, Cs
    from unicorn import UC_HOOK_CODE, Uc
    from unicorn.arm_const import UC_ARM_REG_PC

    from parr_codegen.target.counter import CortexM3
    from parr_codegen.target.elfinfo import function_symbols, object_symbols

    build, _ = firmware
    elf = build / "parr_firmware.elf"
    main_at, main_size = function_symbols(elf)["main"]
    ticks_at, _ = object_symbols(elf)["g_ticks"]
    ex_at, ex_size = object_symbols(elf)["g_exercise"]
    assert ex_size == ctypes.sizeof(exercise_lib.struct)
    cpu = CortexM3(elf, as_flashed=True)
    cpu.uc.mem_map(0xE000E000, 0x1000)  # the System Control Space, as plain memory: we read what was written
    code = bytes(cpu.uc.mem_read(main_at, main_size))
    (wfi,) = [i.address for i in Cs(CS_ARCH_ARM, CS_MODE_THUMB | CS_MODE_MCLASS).disasm(code, main_at)
              if i.mnemonic == "wfi"]
    n_ticks, seen = 2500, [0]

    def on_wfi(uc: Uc, address: int, size: int, _data: object) -> None:
        if seen[0] == n_ticks:  # n_ticks ticks delivered and processed: the loop is waiting again
            uc.emu_stop()
            return
        seen[0] += 1
        (ticks,) = struct.unpack("<I", bytes(uc.mem_read(ticks_at, 4)))
        uc.mem_write(ticks_at, struct.pack("<I", ticks + 1))  # what SysTick_Handler does
        uc.reg_write(UC_ARM_REG_PC, (address + size) | 1)      # the core wakes past the WFI

    cpu.uc.hook_add(UC_HOOK_CODE, on_wfi, begin=wfi, end=wfi)
    cpu.run_from_reset(FLASH, until=None, timeout_us=20_000_000)
    assert seen[0] == n_ticks
    csr, rvr = (struct.unpack("<I", bytes(cpu.uc.mem_read(a, 4)))[0] for a in (SYST_CSR, SYST_RVR))
    assert rvr == 8_000_000 // TICK_HZ - 1 and csr == 0b111  # 8 MHz HSI / 1 kHz; enable, interrupt, core clock
    target_bytes = bytes(cpu.uc.mem_read(ex_at, ex_size))
    on_target = struct.unpack_from(PREFIX_FORMAT, target_bytes)

    ex = exercise_lib.start()
    for _ in range(n_ticks):
        exercise_lib.tick(ex)
    on_host = (ex.alpha, ex.direction, ex.remainder, ex.len[0], ex.len[1], ex.servo, ex.pulses[0], ex.pulses[1],
               ex.status,
               ex.outside_calibration_ticks, ex.neutral_crossings, ex.fault, ex.stopped, ex.speed[0], ex.speed[1],
               ex.pulse_rate[0], ex.pulse_rate[1], ex.over_speed)
    assert on_target == on_host
    assert target_bytes == bytes(ex)  # the tracking state too


def test_isokinetic_feedforward_is_each_legs_speed(exercise_lib: HostExercise, lowered) -> None:
    """Each tick hands the drivers parr_ik_rates' leg speeds at the pose and the exercise's rate (bit for bit the
    model's), in pulses per second: the geometry's leg speeds, whose integral over each second is the change of
    parr_ik's lengths over it. The set-points follow the calibrated lengths, which the paper's DO/PL correction
    makes move up to about 12 % faster: the position loop closes that (printed, not asserted: it is the
    calibration's slope, not an error of the feedforward). No tick is over the speed limit."""
    import numpy as np

    from parr_codegen.fixedpoint.model import run, run_rates

    lib, c = exercise_lib, exercise_lib.consts
    rd = lowered.rate_design("parr_ik_rates")
    rate = SPEED_MDEG_S * (1 << rd.args[0].frac) // 1000
    ex = lib.start()
    rows, speeds, rates, pulses = [], [], [], []
    for _ in range(4000):
        before = (ex.pulses[0], ex.pulses[1])
        lib.tick(ex)
        assert ex.status == 0 and ex.stopped == 0 and ex.over_speed == 0
        rows.append((ex.alpha, ex.direction))
        speeds.append((ex.speed[0], ex.speed[1]))
        rates.append((ex.pulse_rate[0], ex.pulse_rate[1]))
        pulses.append((ex.pulses[0] - before[0], ex.pulses[1] - before[1]))
    alpha = np.array([r[0] for r in rows])
    w = np.array([r[1] for r in rows]) * rate
    zeros = np.zeros_like(alpha)
    _, out = run_rates(rd, lowered, [alpha, zeros, zeros, w, zeros, zeros])
    assert np.array_equal(out[:, 2:], np.array(speeds))
    _, geo = run(lowered.function("parr_ik"), lowered, [alpha, zeros, zeros])
    mm_s = np.array(speeds, dtype=float) * 2.0**-c["SPEED_FRAC_BITS"]
    length = geo * 2.0**-c["LENGTH_FRAC_BITS"]
    # each tick that keeps its direction: the speed times the tick (mm) against the geometric lengths' change over it
    # (a backward difference: off by l'' dt^2 / 2, under a micrometre here); a reversal tick moves both ways
    same = np.flatnonzero(np.diff(np.array([r[1] for r in rows])) == 0) + 1
    moved, fed = length[same] - length[same - 1], mm_s[same] / TICK_HZ
    assert len(same) > 3900 and np.all(np.abs(moved - fed) <= 1e-3 * np.abs(fed) + 1e-5), np.abs(moved - fed).max()
    per_mm = c["PULSES_PER_STEP"] * 2.0 ** c["LENGTH_FRAC_BITS"] / c["STEP_LENGTH"]
    assert np.all(np.abs(np.array(rates) - mm_s * per_mm) <= 1)   # pulses/s: the same speed, rounded
    dp, v = np.array(pulses, dtype=float), np.array(rates, dtype=float)
    ratio = [dp[k:k + 1000].sum(axis=0) / v[k:k + 1000].mean(axis=0) for k in range(0, 3000, 1000)]
    print(f"set-points' change / feedforward, per second: {np.round(ratio, 3).tolist()}")


def test_a_tick_takes_under_a_tenth_of_a_72_mhz_tick(firmware: tuple[Path, str]) -> None:
    """Everything a tick computes (exercise_tick: the feedforward's parr_ik_rates, parr_ik_track, the set-points), in
    the emulator's Cortex-M3 cycle model, over 4000 ticks of the exercise (both directions, across neutral):
    at most 7200 cycles, 10 % of a 1 kHz tick at 72 MHz."""
    from parr_codegen.target.counter import CortexM3
    from parr_codegen.target.elfinfo import object_symbols

    build, _ = firmware
    elf = build / "parr_firmware.elf"
    ex_at, _ = object_symbols(elf)["g_exercise"]
    cpu = CortexM3(elf, as_flashed=True)
    cpu.call("exercise_init", ex_at)
    cycles = [cpu.call("exercise_tick", ex_at).cycles for _ in range(4000)]
    print(f"exercise_tick: {max(cycles)} cycles at most, {sum(cycles) / len(cycles):.0f} on average (budget 7200)")
    assert 0 < max(cycles) <= 7200
