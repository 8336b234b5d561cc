"""firmware_stub/Makefile: BOARD picks the memory map, DEFS and EXTRA_CFLAGS add to the flags, a change of flags
rebuilds, and neither start-up nor the image calls the C library at any optimisation level."""

from __future__ import annotations

import re
import struct
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest

from parr_codegen.target.build import FIRMWARE_DIR
from parr_codegen.target.elfinfo import function_symbols, undefined_symbols
from parr_codegen.target.stub import BOARDS, DEFAULT_BOARD, make_command, make_stub
from parr_codegen.target.toolchain import CM3_ARCH, WARNINGS, run_checked

LINKER_SYMBOLS = {"_sidata", "_sdata", "_edata", "_sbss", "_ebss", "_estack"}
LIBC = {"memcpy", "memset", "memmove", "memclr", "__aeabi_memcpy", "__aeabi_memset", "__aeabi_memclr",
        "__aeabi_memcpy4", "__aeabi_memset4", "__aeabi_memclr4"}
OPTS = ("-O0", "-O1", "-O2", "-Os", "-O3")


def _make(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["make", "-C", str(FIRMWARE_DIR), *args], capture_output=True, text=True, check=False)


@pytest.mark.parametrize("board", sorted(BOARDS))
def test_board_picks_its_memory_map(arm_gcc: str, committed_gen: Path, tmp_path: Path, board: str) -> None:
    """The initial stack pointer is the top of that board's RAM (an STM32F100 has 8 KiB: 0x20002000), every
    vector points into its flash, and every allocated section lies inside flash or RAM."""
    from elftools.elf.elffile import ELFFile

    b = BOARDS[board]
    stub = make_stub(tmp_path, committed_gen, board=board)
    assert f"BOARD={board}" in stub.output
    words = struct.unpack_from("<16I", stub.bin.read_bytes())
    syms = function_symbols(stub.elf)
    assert words[0] == b.ram_top
    assert words[1] == syms["Reset_Handler"][0] | 1
    assert all(b.flash_base <= w & ~1 < b.flash_base + b.flash_size for w in words[1:] if w)
    with stub.elf.open("rb") as fh:
        for sec in ELFFile(fh).iter_sections():
            if sec["sh_flags"] & 0x2 and sec["sh_size"]:  # SHF_ALLOC
                lo, hi = sec["sh_addr"], sec["sh_addr"] + sec["sh_size"]
                assert (b.flash_base <= lo and hi <= b.flash_base + b.flash_size) or \
                       (b.ram_base <= lo and hi <= b.ram_top), (sec.name, hex(lo))


def test_default_board_is_the_parr_controller(arm_gcc: str, committed_gen: Path, tmp_path: Path) -> None:
    stub = make_stub(tmp_path, committed_gen)
    assert f"BOARD={DEFAULT_BOARD}" in stub.output
    assert f"-T {DEFAULT_BOARD}.ld" in (tmp_path / "flags.txt").read_text()


def test_unknown_board_is_refused_naming_the_known_ones(arm_gcc: str, committed_gen: Path, tmp_path: Path) -> None:
    proc = _make(f"GEN={committed_gen}", f"BUILD={tmp_path}", "BOARD=stm32f407")
    assert proc.returncode != 0
    assert "BOARD=stm32f407" in proc.stderr and all(b in proc.stderr for b in BOARDS), proc.stderr
    assert not (tmp_path / "parr_firmware.elf").exists()


def test_ram_overflow_fails_the_link(arm_gcc: str, committed_gen: Path, tmp_path: Path) -> None:
    """sections.ld keeps a stack reserve free above .bss; asking for more than the F100's 8 KiB fails the link."""
    proc = _make(f"GEN={committed_gen}", f"BUILD={tmp_path}", "BOARD=stm32vldiscovery",
                 "EXTRA_LDFLAGS=-Wl,--defsym=_stack_reserve=8192")
    assert proc.returncode != 0 and "RAM overflow" in proc.stderr, proc.stdout + proc.stderr


def _compiled(output: str) -> set[str]:
    """The sources make compiled in this run (from its echoed gcc -c command lines)."""
    return set(re.findall(r"-c (\S+)\.c -o", output))


def test_defs_add_to_cflags_and_changed_flags_rebuild(arm_gcc: str, committed_gen: Path, tmp_path: Path) -> None:
    everything = {"startup", "main", "exercise", str(committed_gen / "parr_kinematics")}
    first = make_stub(tmp_path, committed_gen)
    assert _compiled(first.output) == everything
    assert _compiled(make_stub(tmp_path, committed_gen).output) == set()  # nothing changed: nothing rebuilt
    elf_before = first.elf.stat().st_mtime_ns

    defined = make_stub(tmp_path, committed_gen, defs=["CORE_CLOCK_HZ=72000000u"])
    assert _compiled(defined.output) == everything  # a new define rebuilds every object and relinks
    assert defined.elf.stat().st_mtime_ns != elf_before
    flags = (tmp_path / "flags.txt").read_text()
    assert "-DCORE_CLOCK_HZ=72000000u" in flags
    assert all(w in flags for w in (*WARNINGS, "-O2", "-std=c99", "-mcpu=cortex-m3"))  # added, not replaced
    assert _compiled(make_stub(tmp_path, committed_gen, defs=["CORE_CLOCK_HZ=72000000u"]).output) == set()

    proc = _make(f"GEN={committed_gen}", f"BUILD={tmp_path}", "DEFS=CORE_CLOCK_HZ=72000000u", "EXTRA_CFLAGS=-g")
    assert proc.returncode == 0 and _compiled(proc.stdout) == everything
    assert "-DCORE_CLOCK_HZ=72000000u -g" in (tmp_path / "flags.txt").read_text()
    assert _compiled(make_stub(tmp_path, committed_gen).output) == everything  # and back to the defaults


def test_defines_reach_the_code(arm_gcc: str, committed_gen: Path, tmp_path: Path) -> None:
    """CORE_CLOCK_HZ ends up in the SysTick reload main() writes: 72 MHz / 1 kHz - 1 = 71999 (0x1193f, which
    Thumb-2 cannot encode as an immediate, so it sits in main's literal pool)."""
    def main_words(defs: list[str], build: Path) -> set[int]:
        stub = make_stub(build, committed_gen, defs=defs)
        at, size = function_symbols(stub.elf)["main"]
        code = stub.bin.read_bytes()[at - BOARDS[DEFAULT_BOARD].flash_base:][:size + 4]
        return {struct.unpack_from("<I", code, i)[0] for i in range(0, len(code) - 3, 2)}

    assert 72_000_000 // 1000 - 1 in main_words(["CORE_CLOCK_HZ=72000000u"], tmp_path / "72")
    assert 72_000_000 // 1000 - 1 not in main_words([], tmp_path / "default")


def test_error_in_a_define_is_not_swallowed(arm_gcc: str, committed_gen: Path, tmp_path: Path) -> None:
    """A core clock that is not a whole number of 1 kHz ticks is refused by main.c, not rounded."""
    proc = _make(f"GEN={committed_gen}", f"BUILD={tmp_path}", "DEFS=CORE_CLOCK_HZ=8000500u")
    assert proc.returncode != 0 and "whole number of control ticks" in proc.stderr, proc.stderr


# ---- no C library: start-up at every optimisation level, and the whole image ----

NAIVE_STARTUP = """#include <stdint.h>
extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss;
void reset(void);
void reset(void)
{
    const uint32_t *src = &_sidata;
    uint32_t *dst;
    for (dst = &_sdata; dst < &_edata; ++dst) {
        *dst = *src++;
    }
    for (dst = &_sbss; dst < &_ebss; ++dst) {
        *dst = 0u;
    }
}
"""


def _clang_m3() -> list[str]:
    return ["--target=thumbv7m-none-eabi", "-mcpu=cortex-m3", "-mfloat-abi=soft"]


def _compile_startup(compiler: str, arch: list[str], opt: str, source: Path, obj: Path) -> list[str]:
    run_checked([compiler, *arch, opt, "-std=c99", *WARNINGS, "-ffunction-sections", "-c", source, "-o", obj],
                f"{Path(compiler).name} {opt} {source.name}")
    return undefined_symbols(obj)


@pytest.mark.parametrize("opt", OPTS)
def test_startup_references_no_library_gcc(arm_gcc: str, tmp_path: Path, opt: str) -> None:
    """What startup.o needs from elsewhere is main and the linker's symbols, nothing else: no memcpy/memset."""
    needs = _compile_startup(arm_gcc, list(CM3_ARCH), opt, FIRMWARE_DIR / "startup.c", tmp_path / "startup.o")
    assert set(needs) == LINKER_SYMBOLS | {"main"}, needs


@pytest.mark.parametrize("opt", OPTS)
def test_startup_references_no_library_clang(require: Callable[..., dict[str, str]], tmp_path: Path,
                                             opt: str) -> None:
    clang = require("clang")["clang"]
    needs = _compile_startup(clang, [*_clang_m3(), "-ffreestanding"], opt, FIRMWARE_DIR / "startup.c",
                             tmp_path / "startup.o")
    assert set(needs) == LINKER_SYMBOLS | {"main"}, needs


def test_the_check_sees_the_calls_compilers_invent(arm_gcc: str, tmp_path: Path) -> None:
    """The same check on the textbook loops: GCC at -O2 turns them into memcpy and memset calls, the very
    calls startup.c avoids, so the checks above would catch a regression."""
    (tmp_path / "naive.c").write_text(NAIVE_STARTUP)
    needs = _compile_startup(arm_gcc, list(CM3_ARCH), "-O2", tmp_path / "naive.c", tmp_path / "naive.o")
    assert {"memcpy", "memset"} <= set(needs), needs


def _archive_members(map_file: Path) -> list[str]:
    """The archive members the linker pulled in (the map's "Archive member included ..." section)."""
    text = map_file.read_text()
    m = re.search(r"^Archive member included.*?\n(.*?)\n(?=\S)", text, re.DOTALL | re.MULTILINE)
    if m is None:
        return []
    return re.findall(r"^(\S+\.a\(\S+\))", m.group(1), re.MULTILINE)


@pytest.mark.parametrize("opt", ("-O0", "-O2", "-Os"))
@pytest.mark.parametrize("selftest", (False, True))
def test_image_links_no_c_library(arm_gcc: str, committed_gen: Path, tmp_path: Path, opt: str,
                                  selftest: bool) -> None:
    """The image is linked with -nostdlib and libgcc only, no -lm, and holds no memcpy/memset."""
    stub = make_stub(tmp_path, committed_gen, opt=opt, selftest_ticks=100 if selftest else None,
                     board="stm32vldiscovery" if selftest else None)
    link = [line for line in stub.output.splitlines() if "-o " in line and "parr_firmware.elf" in line]
    assert len(link) == 1 and "-nostdlib" in link[0] and "-lm" not in link[0].split(), link
    members = _archive_members(stub.map)
    assert all("/libgcc.a(" in m for m in members), members
    assert not LIBC & set(function_symbols(stub.elf)), sorted(LIBC & set(function_symbols(stub.elf)))


def test_clean_removes_the_build(arm_gcc: str, committed_gen: Path, tmp_path: Path) -> None:
    build = tmp_path / "b"
    make_stub(build, committed_gen)
    proc = subprocess.run(make_command(build, committed_gen, target="clean"), capture_output=True, text=True, check=False)
    assert proc.returncode == 0 and not build.exists(), proc.stderr


def test_stub_sources_are_warning_free_under_clang(require: Callable[..., dict[str, str]], committed_gen: Path,
                                                   tmp_path: Path) -> None:
    """The stub's own C (self-test included) under clang for the Cortex-M3, with the project's warning set."""
    clang = require("clang")["clang"]
    for name in ("startup.c", "main.c", "exercise.c", "selftest.c"):
        run_checked([clang, *_clang_m3(), "-ffreestanding", "-O2", "-std=c99", *WARNINGS, "-DSTUB_SELFTEST_TICKS=5u",
                     f"-I{committed_gen}", f"-I{FIRMWARE_DIR}", "-c", FIRMWARE_DIR / name,
                     "-o", tmp_path / f"{name}.o"], f"clang {name}")
