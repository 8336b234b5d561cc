"""Where parr_ik's instructions go: executed instructions attributed to the parts of the generated C.

Every executed address is mapped to a line of parr_kinematics.c through the DWARF of a -g build (-g does not
change the code GCC emits). An address inside an inlined helper (parr_mulhi, ...) counts for the line that
called it. The line's text names its part: a range check, an op of a sin/cos kernel, of l^2, of a square root,
the test against the actuators' reach, or the entry and exit (prologue, stores of len[], return) — the op names are the lowering's.
"""

from __future__ import annotations

import re
from bisect import bisect_right
from collections import Counter
from pathlib import Path

from elftools.elf.elffile import ELFFile

PARTS = ("trig", "l^2", "square roots", "range checks", "reach test", "entry/exit")
_OP = re.compile(r"^\s*const int32_t (\w+) =")
_TRIG = re.compile(r"^((alpha|beta|gamma)_|[sc]_(alpha|beta|gamma)|ph\d*_)")
_SQRT = re.compile(r"^l[12]_")


def part_of_line(text: str) -> str:
    """The part a line of the generated C belongs to."""
    if "PARR_LEG_LENGTH_" in text or "PARR_OUT_OF_REACH" in text:
        return "reach test"
    if "PARR_OUT_OF_RANGE" in text or re.search(r"\bif \(+\w+ < PARR_\w+_MIN", text):
        return "range checks"
    m = _OP.match(text)
    if not m:
        return "entry/exit"
    name = m.group(1)
    if _TRIG.match(name):
        return "trig"
    if _SQRT.match(name):
        return "square roots"
    return "l^2"


class LineMap:
    """address -> line of one source file, with inlined code attributed to its call site."""

    def __init__(self, elf_path: Path, source_name: str):
        self.source = source_name
        self._rows: list[tuple[int, int]] = []            # (address, line), sorted
        self._inlined: list[tuple[int, int, int]] = []    # (lo, hi, call line) of outermost inlined calls
        with elf_path.open("rb") as fh:
            elf = ELFFile(fh)
            dwarf = elf.get_dwarf_info()
            for cu in dwarf.iter_CUs():
                if not cu.get_top_DIE().get_full_path().endswith(source_name):
                    continue
                self._read_lines(dwarf, cu)
                self._read_inlined(dwarf, cu)
        self._rows.sort()
        self._addrs = [a for a, _ in self._rows]

    def _read_lines(self, dwarf, cu) -> None:
        prog = dwarf.line_program_for_CU(cu)
        files = {i: e.name.decode() for i, e in enumerate(prog["file_entry"], start=0 if cu["version"] >= 5 else 1)}
        for entry in prog.get_entries():
            st = entry.state
            if st is None or st.end_sequence:
                continue
            if files.get(st.file, "").endswith(self.source):
                self._rows.append((st.address, st.line))

    def _read_inlined(self, dwarf, cu) -> None:
        def walk(die, depth_inline: int) -> None:
            for child in die.iter_children():
                if child.tag == "DW_TAG_inlined_subroutine" and depth_inline == 0:
                    line = child.attributes["DW_AT_call_line"].value
                    for lo, hi in _ranges(dwarf, cu, child):
                        self._inlined.append((lo, hi, line))
                    walk(child, 1)
                else:
                    walk(child, depth_inline + (child.tag == "DW_TAG_inlined_subroutine"))

        walk(cu.get_top_DIE(), 0)

    def line(self, address: int) -> int | None:
        for lo, hi, line in self._inlined:
            if lo <= address < hi:
                return line
        i = bisect_right(self._addrs, address) - 1
        return self._rows[i][1] if i >= 0 else None


def _ranges(dwarf, cu, die) -> list[tuple[int, int]]:
    attrs = die.attributes
    if "DW_AT_low_pc" in attrs:
        lo = attrs["DW_AT_low_pc"].value
        hi = attrs["DW_AT_high_pc"]
        return [(lo, lo + hi.value if hi.form != "DW_FORM_addr" else hi.value)]
    if "DW_AT_ranges" in attrs:
        rl = dwarf.range_lists().get_range_list_at_offset(attrs["DW_AT_ranges"].value, cu=cu)
        base = cu.get_top_DIE().attributes.get("DW_AT_low_pc")
        b = base.value if base else 0
        out = []
        for r in rl:
            if hasattr(r, "begin_offset"):
                if getattr(r, "is_absolute", False):
                    out.append((r.begin_offset, r.end_offset))
                else:
                    out.append((b + r.begin_offset, b + r.end_offset))
        return out
    return []


def profile(addresses: Counter[int], lines: LineMap, source_text: str, calls: int) -> dict[str, float]:
    """Mean executed instructions per call by part."""
    text = source_text.splitlines()
    out: Counter[str] = Counter()
    for address, times in addresses.items():
        line = lines.line(address)
        part = part_of_line(text[line - 1]) if line and 0 < line <= len(text) else "entry/exit"
        out[part] += times
    return {p: out[p] / calls for p in PARTS}
