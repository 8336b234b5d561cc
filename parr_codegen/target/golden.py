"""The golden-vector run: one runner source built for the host and for a QEMU-emulated Cortex-M3."""

from __future__ import annotations

import subprocess
from dataclasses import dataclass
from pathlib import Path

from parr_codegen.target.build import C_DIR, FIRMWARE_DIR, SOURCE, require_firmware_dir
from parr_codegen.target.dispatch import write_dispatch
from parr_codegen.target.toolchain import WARNINGS, ToolchainError, cross_compile, cross_link, require_tool, run_checked

QEMU_MACHINE = "lm3s6965evb"
QEMU_TIMEOUT_S = 60.0


@dataclass(frozen=True)
class Output:
    """One case's result as the runner printed it: status, len[0..1] and *servo (parr_ik_track's; 0x5A5A5A5A for
    the other functions) as signed int32."""

    status: int
    len0: int
    len1: int
    servo: int


def _signed(hex_word: str) -> int:
    v = int(hex_word, 16)
    return v - (1 << 32) if v & 0x80000000 else v


def parse_output(text: str, n_cases: int) -> list[Output]:
    """Strict parse: exactly n_cases result lines then END; anything else means the run went wrong."""
    lines = text.splitlines()
    if len(lines) != n_cases + 1 or lines[-1] != "END":
        tail = "\n".join(lines[-5:])
        raise ValueError(f"expected {n_cases} result lines and END, got {len(lines)} lines ending:\n{tail}")
    out = []
    for line in lines[:-1]:
        s, a, b, c = line.split(" ")
        out.append(Output(_signed(s), _signed(a), _signed(b), _signed(c)))
    return out


def _write_vectors(work: Path, vectors_h: str) -> None:
    """The runner's two generated headers: the cases, and the dispatch of the API by function number."""
    work.mkdir(parents=True, exist_ok=True)
    (work / "golden_vectors.h").write_text(vectors_h)
    write_dispatch(work)


def build_host_runner(gen_dir: Path, vectors_h: str, work: Path) -> Path:
    """Host gcc build of the same runner and generated C, warnings as errors."""
    gcc = require_tool("gcc")
    _write_vectors(work, vectors_h)
    exe = work / "golden_host"
    run_checked([gcc, "-O2", "-std=c99", *WARNINGS, "-DPARR_HOST", f"-I{gen_dir}", f"-I{work}",
                 C_DIR / "golden_runner.c", gen_dir / SOURCE, "-o", exe, "-lm"], "host build of the golden runner")
    return exe


def run_host(exe: Path, timeout: float = QEMU_TIMEOUT_S) -> str:
    proc = subprocess.run([str(exe)], capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)
    if proc.returncode != 0:
        raise ToolchainError(f"{exe.name} exited {proc.returncode}: {proc.stderr}")
    return proc.stdout


def build_qemu_image(gen_dir: Path, vectors_h: str, work: Path) -> Path:
    """Cortex-M3 image: the firmware's start-up and sections, the runner, the generated C."""
    _write_vectors(work, vectors_h)
    require_firmware_dir()
    objs = []
    for src in (FIRMWARE_DIR / "startup.c", C_DIR / "golden_runner.c", gen_dir / SOURCE):
        obj = work / (src.stem + ".o")
        cross_compile(src, obj, [gen_dir, work])
        objs.append(obj)
    elf = work / "golden_cm3.elf"
    cross_link(objs, elf, ["--specs=nano.specs", "-nostartfiles", "-Wl,--gc-sections", f"-L{FIRMWARE_DIR}",
                           "-T", str(C_DIR / "lm3s6965evb.ld")], ["-lm"])  # -lm: float variants
    return elf


def qemu_command(image: Path) -> list[str]:
    qemu = require_tool("qemu-system-arm")
    return [qemu, "-M", QEMU_MACHINE, "-cpu", "cortex-m3", "-nographic", "-monitor", "none", "-serial", "none",
            "-chardev", "stdio,id=sh0", "-semihosting-config", "enable=on,target=native,chardev=sh0",
            "-kernel", str(image)]


def run_qemu(image: Path, timeout: float = QEMU_TIMEOUT_S) -> str:
    """Run the image to its semihosting exit; a crash (non-zero exit) or a hang (timeout) raises."""
    cmd = qemu_command(image)
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired as exc:
        raise ToolchainError(f"QEMU did not exit within {timeout} s (hang or fault loop): {' '.join(cmd)}") from exc
    if proc.returncode != 0:
        raise ToolchainError(f"QEMU exited {proc.returncode}: {proc.stderr}\n{proc.stdout[-500:]}")
    return proc.stdout
