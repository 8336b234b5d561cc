"""What an object or image contains: referenced symbols, section sizes, stack use, constants (pyelftools)."""

from __future__ import annotations

import re
import struct
from dataclasses import dataclass
from pathlib import Path

from elftools.elf.elffile import ELFFile
from elftools.elf.sections import SymbolTableSection

#: symbols that betray floating point or 64-bit division in code meant to be integer-only
FORBIDDEN_PATTERNS = (
    r"__aeabi_f\w*", r"__aeabi_d\w*", r"__aeabi_[iu]?l\w*div\w*", r"__aeabi_l\w*mod", r"__(div|mod|udiv|umod)di3",
    r"__\w*(sf|df)\w*",  # libgcc's soft-float helpers by their generic names (__addsf3, __floatsidf, ...)
    r"(sin|cos|tan|asin|acos|atan|atan2|sqrt|pow|exp|log|floor|ceil|round|lround|fabs|fmod|hypot)[fl]?",
)
FORBIDDEN_RE = re.compile(r"^(?:" + "|".join(FORBIDDEN_PATTERNS) + r")$")


def undefined_symbols(obj: Path) -> list[str]:
    """Names the object needs from elsewhere (its relocations' targets), sorted."""
    with obj.open("rb") as fh:
        elf = ELFFile(fh)
        names = set()
        for sec in elf.iter_sections():
            if isinstance(sec, SymbolTableSection):
                for sym in sec.iter_symbols():
                    if sym.name and sym["st_shndx"] == "SHN_UNDEF":
                        names.add(sym.name)
    return sorted(names)


def forbidden_symbols(obj: Path) -> list[str]:
    """The undefined symbols that are float helpers, 64-bit division helpers or libm functions."""
    return [s for s in undefined_symbols(obj) if FORBIDDEN_RE.match(s)]


@dataclass(frozen=True)
class SectionSizes:
    text: int
    rodata: int
    data: int
    bss: int

    @property
    def code(self) -> int:
        """Flash the generated functions take: .text + .rodata."""
        return self.text + self.rodata

    @property
    def static_ram(self) -> int:
        return self.data + self.bss


def section_sizes(path: Path) -> SectionSizes:
    """Allocated section sizes by kind, summed over -ffunction-sections/-fdata-sections subsections."""
    sizes = {"text": 0, "rodata": 0, "data": 0, "bss": 0}
    with path.open("rb") as fh:
        for sec in ELFFile(fh).iter_sections():
            flags = sec["sh_flags"]
            if not flags & 0x2 or sec["sh_size"] == 0:  # SHF_ALLOC
                continue
            name = sec.name
            for kind in ("text", "rodata", "data", "bss"):
                if name == f".{kind}" or name.startswith(f".{kind}."):
                    sizes[kind] += sec["sh_size"]
    return SectionSizes(**sizes)


@dataclass(frozen=True)
class StackUse:
    function: str
    bytes: int
    qualifier: str  # "static", "dynamic", "dynamic,bounded"


def stack_usage(su_file: Path) -> list[StackUse]:
    """Parse gcc's -fstack-usage report (file:line:col:function<TAB>bytes<TAB>qualifier)."""
    out = []
    for line in su_file.read_text().splitlines():
        where, nbytes, qualifier = line.rsplit("\t", 2)
        out.append(StackUse(where.rsplit(":", 1)[-1], int(nbytes), qualifier))
    return out


def function_symbols(elf_path: Path) -> dict[str, tuple[int, int]]:
    """Function name -> (address with the Thumb bit cleared, size)."""
    return {name: (addr & ~1, size) for name, (addr, size) in _defined_symbols(elf_path, "STT_FUNC").items()}


def object_symbols(elf_path: Path) -> dict[str, tuple[int, int]]:
    """Data object name -> (address, size)."""
    return _defined_symbols(elf_path, "STT_OBJECT")


def _defined_symbols(elf_path: Path, kind: str) -> dict[str, tuple[int, int]]:
    out: dict[str, tuple[int, int]] = {}
    with elf_path.open("rb") as fh:
        for sec in ELFFile(fh).iter_sections():
            if isinstance(sec, SymbolTableSection):
                for sym in sec.iter_symbols():
                    if sym["st_info"]["type"] == kind and sym["st_shndx"] != "SHN_UNDEF":
                        out[sym.name] = (sym["st_value"], sym["st_size"])
    return out


def read_int32_symbols(elf_path: Path, prefix: str) -> dict[str, int]:
    """Values of the initialised `const int32_t` objects whose names start with prefix (name without it)."""
    out: dict[str, int] = {}
    with elf_path.open("rb") as fh:
        elf = ELFFile(fh)
        for sec in elf.iter_sections():
            if not isinstance(sec, SymbolTableSection):
                continue
            for sym in sec.iter_symbols():
                if not sym.name.startswith(prefix) or sym["st_info"]["type"] != "STT_OBJECT":
                    continue
                holder = elf.get_section(sym["st_shndx"])
                offset = sym["st_value"] - (holder["sh_addr"] if elf["e_type"] == "ET_EXEC" else 0)
                (value,) = struct.unpack_from("<i", holder.data(), offset)
                out[sym.name[len(prefix):]] = value
    return out
