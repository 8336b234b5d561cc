"""Is the generated firmware on disk what the generator would write now? (`parr-codegen check`)

The committed files in firmware_stub/generated/ are an output of the robot and calibration files. A CI job must
fail when someone changes an input (or hand-edits an output) without regenerating, and a developer wants to see
exactly what would change. So `check` regenerates in memory (the generator never touches the disk) and compares
byte for byte; it writes nothing.

Which files count as "extra" (a rule of this tool): a file in the output folder that the generator did not
produce now but that looks generated, i.e. a regular, non-hidden file in the folder itself (not in sub-folders)
whose name starts with the stem of a generated file and ends with one of their suffixes (`parr_kinematics*.c`,
`parr_kinematics*.h`: e.g. a leftover `parr_kinematics_q15.h` from an older generator), or whose first lines
carry the generator's "DO NOT EDIT" banner. Other files (a README, a hand-written `board.h`, an object file
`parr_kinematics.o` from compiling in place) are the user's and are ignored. Hidden files are ignored too: a
crash of an atomic write can leave `.parr_kinematics.h.XXXX.tmp`, which no build picks up.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from pathlib import Path

from parr_codegen.errors import InputError
from parr_codegen.inputs.calibration import Calibration
from parr_codegen.inputs.robot import Robot

#: text every generated file carries near its top ("DO NOT EDIT - regenerate with: <command>")
BANNER_MARKER = "DO NOT EDIT"
#: how many leading lines of a file are searched for the banner marker
BANNER_LINES = 12


@dataclass(frozen=True)
class CheckResult:
    """The comparison of the freshly generated files with one output folder."""

    out_dir: Path
    identical: tuple[str, ...] = ()
    stale: dict[str, str] = field(default_factory=dict)    # file name -> unified diff (on disk -> regenerated)
    missing: tuple[str, ...] = ()
    extra: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """True when the folder holds exactly the generated files, byte for byte."""
        return not (self.stale or self.missing or self.extra)


def _decode(data: bytes) -> str:
    """Text for the diff; undecodable bytes are shown, not hidden, so a corrupted file still diffs."""
    return data.decode("utf-8", errors="replace")


def unified_diff(name: str, on_disk: str, regenerated: str, out_dir: Path) -> str:
    """A unified diff from the committed file (a/) to the regenerated one (b/), like `git diff`."""
    rel = (out_dir / name).as_posix()
    lines = difflib.unified_diff(on_disk.splitlines(keepends=True), regenerated.splitlines(keepends=True),
                                 fromfile=f"a/{rel}", tofile=f"b/{rel}")
    text = "".join(line if line.endswith("\n") else line + "\n\\ No newline at end of file\n" for line in lines)
    if not text:   # same lines, different bytes (e.g. CRLF vs LF): say so rather than print an empty diff
        text = f"--- a/{rel}\n+++ b/{rel}\n(files differ only in line endings or trailing bytes)\n"
    return text


def _looks_generated(path: Path, stems: set[str], suffixes: set[str]) -> bool:
    """The "extra" rule of the module docstring: generated-style name, or the generator's banner."""
    if path.suffix in suffixes and any(path.name.startswith(stem) for stem in stems):
        return True
    try:
        with path.open("r", encoding="utf-8", errors="replace") as fh:
            head = [fh.readline() for _ in range(BANNER_LINES)]
    except OSError:
        return False
    return any(BANNER_MARKER in line for line in head)


def _stem(name: str) -> str:
    return name.split(".", 1)[0]


def find_extra(expected_names: set[str], out_dir: Path) -> tuple[str, ...]:
    """Files in out_dir that look generated but are not produced now (sorted, for stable output)."""
    if not out_dir.is_dir():
        return ()
    stems = {_stem(n) for n in expected_names}
    suffixes = {Path(n).suffix for n in expected_names}
    extra = [p.name for p in out_dir.iterdir()
             if p.is_file() and not p.name.startswith(".") and p.name not in expected_names
             and _looks_generated(p, stems, suffixes)]
    return tuple(sorted(extra))


def require_folder_or_absent(out_dir: str | Path) -> Path:
    """An absent folder is fine (every file is then missing); a file where the folder should be is bad input."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(out, "--out must be a folder, this is a file")
    return out


def compare_files(expected: dict[str, str], out_dir: str | Path) -> CheckResult:
    """Compare generated texts (file name -> text) with the files in out_dir, byte for byte; read only."""
    out = require_folder_or_absent(out_dir)
    identical: list[str] = []
    stale: dict[str, str] = {}
    missing: list[str] = []
    for name in sorted(expected):
        path = out / name
        if not path.is_file():
            missing.append(name)
            continue
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise InputError(path, f"cannot read file ({exc.strerror})") from exc
        if data == expected[name].encode("utf-8"):
            identical.append(name)
        else:
            stale[name] = unified_diff(name, _decode(data), expected[name], out)
    return CheckResult(out, tuple(identical), stale, tuple(missing), find_extra(set(expected), out))


def check(robot: Robot, calibration: Calibration, out_dir: str | Path, numeric: str = "fixed") -> CheckResult:
    """Regenerate in memory from the loaded inputs and compare with out_dir (writes nothing)."""
    require_folder_or_absent(out_dir)   # fail before the (slow) generation, not after it
    # imported here, not at the top: the generator's SymPy stack loads only when a check runs
    from parr_codegen.codegen.generate import generate

    return compare_files(generate(robot, calibration, numeric=numeric), out_dir)


def format_report(result: CheckResult) -> str:
    """What `check` prints: the diffs first (for the reader), then a one-line-per-problem summary."""
    parts = [result.stale[name] for name in sorted(result.stale)]
    where = result.out_dir.as_posix()
    if result.ok:
        parts.append(f"{where}: {len(result.identical)} generated file(s) up to date\n")
        return "".join(parts)
    for name in sorted(result.stale):
        parts.append(f"stale:   {where}/{name}\n")
    for name in result.missing:
        parts.append(f"missing: {where}/{name}\n")
    for name in result.extra:
        parts.append(f"extra:   {where}/{name} (looks generated but is not produced by these inputs)\n")
    return "".join(parts)
