"""The firmware stub as its user builds it (firmware_stub/Makefile), and its semihosting self-test on QEMU's STM32
board model: the one place that knows the boards, the QEMU command line and the self-test's report format."""

from __future__ import annotations

import re
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from parr_codegen.target.build import FIRMWARE_DIR
from parr_codegen.target.toolchain import ToolchainError, require_tool


@dataclass(frozen=True)
class Board:
    """A memory map of firmware_stub/<name>.ld."""

    name: str
    flash_size: int
    ram_size: int
    flash_base: int = 0x08000000
    ram_base: int = 0x20000000

    @property
    def ram_top(self) -> int:
        """The initial stack pointer: the end of SRAM."""
        return self.ram_base + self.ram_size


BOARDS = {b.name: b for b in (Board("stm32f103zet6", 512 * 1024, 64 * 1024),
                              Board("stm32vldiscovery", 128 * 1024, 8 * 1024))}
DEFAULT_BOARD = "stm32f103zet6"

#: QEMU's -M stm32vldiscovery: an STM32F100 whose core runs at 24 MHz (no RCC is modelled)
QEMU_BOARD = "stm32vldiscovery"
QEMU_CORE_CLOCK_HZ = 24_000_000
#: -icount shift: one guest instruction per 2^shift ns of emulated time, so the run is deterministic
QEMU_ICOUNT_SHIFT = 5
QEMU_TIMEOUT_S = 30.0

#: the self-test's exit statuses (firmware_stub/selftest.c)
EXIT_DONE, EXIT_EXERCISE_FAULT, EXIT_EXERCISE_STOPPED, EXIT_EXCEPTION, EXIT_TICK_BUDGET = 0, 1, 2, 3, 4


@dataclass(frozen=True)
class StubBuild:
    build: Path
    output: str  # make's stdout and stderr

    @property
    def elf(self) -> Path:
        return self.build / "parr_firmware.elf"

    @property
    def bin(self) -> Path:
        return self.build / "parr_firmware.bin"

    @property
    def map(self) -> Path:
        return self.build / "parr_firmware.map"


def make_command(build: Path, gen: Path, *, board: str | None = None, defs: Sequence[str] = (),
                 opt: str | None = None, selftest_ticks: int | None = None, target: str = "all") -> list[str]:
    """`make -C firmware_stub` with the Makefile's own variables (only those given are set)."""
    cmd = [require_tool("make"), "-C", str(FIRMWARE_DIR), f"GEN={gen}", f"BUILD={build}"]
    if board is not None:
        cmd.append(f"BOARD={board}")
    if defs:
        cmd.append("DEFS=" + " ".join(defs))
    if opt is not None:
        cmd.append(f"OPT={opt}")
    if selftest_ticks is not None:
        cmd.append(f"SELFTEST_TICKS={selftest_ticks}")
    return [*cmd, target]


def make_stub(build: Path, gen: Path, *, board: str | None = None, defs: Sequence[str] = (),
              opt: str | None = None, selftest_ticks: int | None = None) -> StubBuild:
    """Build the stub with its Makefile; a failed build raises with make's output."""
    cmd = make_command(build, gen, board=board, defs=defs, opt=opt, selftest_ticks=selftest_ticks)
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise ToolchainError(f"{' '.join(cmd)} failed (exit {proc.returncode}):\n{proc.stdout}{proc.stderr}")
    return StubBuild(build, proc.stdout + proc.stderr)


def qemu_command(elf: Path, log: Path | None = None) -> list[str]:
    """QEMU's STM32 board booting the ELF, semihosting on stdout; with log, QEMU's complaints about the guest
    (an access to an unimplemented peripheral, a guest error) go to that file."""
    qemu = require_tool("qemu-system-arm")
    cmd = [qemu, "-M", QEMU_BOARD, "-nographic", "-monitor", "none", "-serial", "none",
           "-icount", f"shift={QEMU_ICOUNT_SHIFT},sleep=off",
           "-chardev", "stdio,id=semihost", "-semihosting-config", "enable=on,target=native,chardev=semihost"]
    if log is not None:
        cmd += ["-d", "unimp,guest_errors", "-D", str(log)]
    return [*cmd, "-kernel", str(elf)]


@dataclass(frozen=True)
class ReportLine:
    word: str
    fields: dict[str, int]


@dataclass(frozen=True)
class SelftestRun:
    returncode: int
    stdout: str
    lines: tuple[ReportLine, ...]
    log: str  # QEMU's -d unimp,guest_errors output, "" when the guest touched only what the model implements

    def all(self, word: str) -> list[dict[str, int]]:
        return [line.fields for line in self.lines if line.word == word]

    def one(self, word: str) -> dict[str, int]:
        found = self.all(word)
        if len(found) != 1:
            raise ValueError(f"expected one {word} line, got {len(found)}:\n{self.stdout}")
        return found[0]


_LINE = re.compile(r"^([A-Z_]+)((?: [a-z0-9_]+=-?(?:0x[0-9a-f]+|[0-9]+))*)$")


def parse_report(text: str) -> tuple[ReportLine, ...]:
    """Strict: every line is `WORD key=value ...` with decimal or 0x-hex integers, or it is an error."""
    out = []
    for number, line in enumerate(text.splitlines(), 1):
        m = _LINE.match(line)
        if m is None:
            raise ValueError(f"self-test report line {number} is not `WORD key=value ...`: {line!r}")
        fields = {}
        for item in m.group(2).split():
            key, value = item.split("=")
            fields[key] = int(value, 0)
        out.append(ReportLine(m.group(1), fields))
    return tuple(out)


def run_selftest(elf: Path, log: Path, timeout: float = QEMU_TIMEOUT_S) -> SelftestRun:
    """Boot the self-test image on QEMU's STM32 board; a hang raises, any exit status is returned."""
    cmd = qemu_command(elf, log)
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False, timeout=timeout, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired as exc:
        raise ToolchainError(f"QEMU did not exit within {timeout} s (hang, or a fault with no report): "
                             f"{' '.join(cmd)}") from exc
    if proc.stderr.strip():
        raise ToolchainError(f"QEMU complained (exit {proc.returncode}): {proc.stderr}")
    return SelftestRun(proc.returncode, proc.stdout, parse_report(proc.stdout),
                       log.read_text() if log.exists() else "")
