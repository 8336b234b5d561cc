"""The instruction counter counts exactly, IT-skipped instructions included; the emulated calls are right."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from parr_codegen.target.toolchain import CM3_ARCH, run_checked

ASM = Path(__file__).parent / "asm" / "known.S"


@pytest.fixture(scope="module")
def known_elf(emulator: None, arm_gcc: str, tmp_path_factory: pytest.TempPathFactory) -> Path:
    elf = tmp_path_factory.mktemp("known") / "known.elf"
    run_checked([arm_gcc, *CM3_ARCH, "-nostdlib", "-nostartfiles", "-Wl,-Ttext=0x0", "-Wl,--entry=loop",
                 str(ASM), "-o", str(elf)], "assembling known.S")
    return elf


def test_unicorn_code_hook_misses_it_instructions_whose_condition_fails(known_elf: Path) -> None:
    """Why the counter hooks blocks: a per-instruction hook is not called for a failed IT-block instruction,
    although the Cortex-M3 issues it. r0 = 0 fails 1 + 4 of them, r0 = 5 fails 1."""
    from parr_codegen.target.counter import CortexM3

    cpu = CortexM3(known_elf, trace_code=True)
    for arg, skipped, result in ((0, 5, 2), (5, 1, 5)):
        res = cpu.call("it_block", arg)
        assert res.ret == result
        assert cpu.last_code_hooks == 12 - skipped
        assert res.instructions == 12


@pytest.mark.parametrize("n", [1, 2, 7, 100])
def test_counts_and_cycles_of_a_loop(known_elf: Path, n: int) -> None:
    from parr_codegen.target.counter import CortexM3

    cpu = CortexM3(known_elf, trace_code=True)
    res = cpu.call("loop", n)
    assert res.instructions == 2 + 2 * n == cpu.last_code_hooks  # no IT block: both counters agree
    assert res.cycles == 4 * n + 2


def test_stack_high_water_mark(known_elf: Path) -> None:
    from parr_codegen.target.counter import CortexM3

    cpu = CortexM3(known_elf)
    cpu.paint_stack()
    cpu.call("stack32")
    assert cpu.stack_high_water() == 32


def test_pointer_argument_and_untouched_marker(known_elf: Path) -> None:
    from parr_codegen.target.counter import CortexM3

    cpu = CortexM3(known_elf)
    res = cpu.call("add_sub", 7, -3)
    assert (res.ret, res.out) == (0, (4, 10))
    assert cpu.call("loop", 1).out == (0x5A5A5A5A, 0x5A5A5A5A)  # out not written: the marker stays


def test_unicorn_agrees_with_qemu_on_generated_code(qemu: str, emulator: None, committed_gen: Path,
                                                    tmp_path: Path) -> None:
    """Cross-check of the two emulators on the committed fixed-point code over the golden vectors."""
    from parr_codegen.inputs.calibration import load_calibration
    from parr_codegen.target import golden
    from parr_codegen.target.build import build_object, header_constants, link_call_image
    from parr_codegen.target.counter import CortexM3
    from parr_codegen.target.vectors import Limits, golden_cases, render_header

    consts = header_constants(committed_gen, tmp_path)
    cases = golden_cases(Limits.from_constants(consts), load_calibration(), n_random=200)
    image = golden.build_qemu_image(committed_gen, render_header(cases), tmp_path / "q")
    want = golden.parse_output(golden.run_qemu(image), len(cases))
    cpu = CortexM3(link_call_image([build_object(committed_gen, tmp_path).obj], tmp_path / "u.elf"))
    for case, w in zip(cases, want):
        res = cpu.call(case.function, *case.args)
        assert (res.ret, *res.out) == (w.status, w.len0, w.len1), case


@pytest.mark.parametrize("numeric,n_points", [("fixed", 200), ("float32", 15), ("float64", 10)])
def test_block_count_exceeds_code_hooks_only_by_it_skipped_instructions(
        emulator: None, fresh_gen: Callable[[str], Path], tmp_path: Path, numeric: str, n_points: int) -> None:
    """On real code (the soft-float library is full of IT blocks): every instruction the block count adds over
    the per-instruction hook sits inside an IT block, so a block is never counted past where execution left it."""
    from parr_codegen.target.build import build_object, header_constants, link_call_image
    from parr_codegen.target.counter import CortexM3
    from parr_codegen.target.vectors import Limits, random_points

    gen = fresh_gen(numeric)
    cpu = CortexM3(link_call_image([build_object(gen, tmp_path).obj], tmp_path / "v.elf"), trace_code=True)
    points = random_points(Limits.from_constants(header_constants(gen, tmp_path)), n_points)
    skipped_total = 0
    for fn, pts in points.items():
        for p in pts:
            res = cpu.call(fn, *p)
            unhooked = cpu.last_unhooked()
            assert all(in_it for _, _, in_it in unhooked), [u for u in unhooked if not u[2]][:5]
            assert res.instructions == cpu.last_code_hooks + len(unhooked)
            skipped_total += len(unhooked)
    if numeric != "fixed":
        assert skipped_total > 0  # the soft-float routines do skip IT-block instructions: the case is exercised


def test_cycle_table(emulator: None, arm_gcc: str, tmp_path: Path) -> None:
    """The documented Cortex-M3 costs (TRM instruction timings, P = 2, worst-case multiply/divide)."""
    from capstone import CS_ARCH_ARM, CS_MODE_MCLASS, CS_MODE_THUMB, Cs
    from elftools.elf.elffile import ELFFile

    from parr_codegen.target.timing import InsnCost, insn_class, insn_cost

    obj = tmp_path / "timing.o"
    run_checked([arm_gcc, *CM3_ARCH, "-c", str(ASM.parent / "timing.S"), "-o", str(obj)], "assembling timing.S")
    with obj.open("rb") as fh:
        code = ELFFile(fh).get_section_by_name(".text").data()
    md = Cs(CS_ARCH_ARM, CS_MODE_THUMB | CS_MODE_MCLASS)
    md.detail = True
    got = [(insn_class(i), insn_cost(i)) for i in md.disasm(code, 0)][:13]  # stop before the literal pool
    assert got == [("adds", InsnCost(1, 0)), ("mul", InsnCost(1, 0)), ("mla", InsnCost(2, 0)),
                   ("smull", InsnCost(5, 0)), ("smlal", InsnCost(7, 0)), ("sdiv", InsnCost(12, 0)),
                   ("ldr", InsnCost(2, 0)), ("ldr-literal", InsnCost(2, 0)), ("ldrd", InsnCost(3, 0)),
                   ("str", InsnCost(2, 0)), ("push", InsnCost(6, 0)), ("pop", InsnCost(6, 2)), ("bx", InsnCost(1, 2))]


def test_image_reaching_the_scratch_area_is_refused(emulator: None, arm_gcc: str, tmp_path: Path) -> None:
    """Arguments by pointer and the stack live at the top of RAM; an image whose data reach them is refused,
    not silently corrupted (the soft-float images keep newlib's .data at the bottom of RAM)."""
    from parr_codegen.target.build import C_DIR, FIRMWARE_DIR
    from parr_codegen.target.counter import CortexM3, EmulationError

    src = tmp_path / "big.c"
    src.write_text("#include <stdint.h>\nint32_t big[15800] = {1};\nint32_t f(void);\nint32_t f(void)\n{\n"
                   "    return big[0];\n}\n")
    elf = tmp_path / "big.elf"
    run_checked([arm_gcc, *CM3_ARCH, "-O2", "--specs=nano.specs", "-nostartfiles", f"-L{FIRMWARE_DIR}", "-T",
                 str(C_DIR / "lm3s6965evb.ld"), "-Wl,--entry=f", str(src), "-o", str(elf)], "linking big.c")
    with pytest.raises(EmulationError, match="overlaps"):
        CortexM3(elf)


def test_stacked_arguments_are_the_callers_not_the_callees_stack(emulator: None, tmp_path: Path) -> None:
    """parr_ik_track's len and servo are its fifth and sixth arguments, on the caller's stack: the measured depth
    of a call is what gcc's -fstack-usage says of the functions it runs (the paper model's parr_ik_track, then the
    deepest of its callees), not that plus the 8 bytes of arguments the harness pushed."""
    from target.conftest import COMMITTED_GEN

    from parr_codegen.target.build import build_object, link_call_image
    from parr_codegen.target.counter import STATE, CortexM3

    report = build_object(COMMITTED_GEN, tmp_path)
    static = {s.function: s.bytes for s in report.stack}
    cpu = CortexM3(link_call_image([report.obj], tmp_path / "t.elf"))
    cpu.call("parr_track_init", STATE)
    cpu.paint_stack()
    for pose in ((0, 0, 0), (1 << 16, 0, 0), (0, 1 << 16, 0), (1 << 16, 1 << 16, 1 << 16)):
        cpu.call("parr_ik_track", STATE, *pose, servo_out=True)
    callees = max(static[f] for f in ("parr_ik", "parr_ik_dopl", "parr_ik_inev"))
    assert cpu.stack_high_water() == static["parr_ik_track"] + callees
