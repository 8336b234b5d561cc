"""An emulated Cortex-M3 (unicorn) that calls functions of an ELF image and counts executed instructions.

Why blocks, not a code hook: unicorn's UC_HOOK_CODE does not fire for an instruction inside an IT block whose
condition fails (tests/target/test_cm3_counter.py shows it), yet the real core issues it (it costs a cycle and
counts as executed). A translated block, in contrast, is always run to its end once entered (a block ends at
the first instruction that may change the flow), IT-skipped instructions included. So the counter hooks block
entries and counts each block's instructions by disassembling it once (capstone), which is also ~5x fewer
Python callbacks than a per-instruction hook.
"""

from __future__ import annotations

import struct
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from capstone import CS_ARCH_ARM, CS_MODE_MCLASS, CS_MODE_THUMB, Cs
from elftools.elf.elffile import ELFFile
from unicorn import UC_ARCH_ARM, UC_HOOK_BLOCK, UC_HOOK_CODE, UC_MODE_MCLASS, UC_MODE_THUMB, Uc, UcError
from unicorn.arm_const import (
    UC_ARM_REG_LR,
    UC_ARM_REG_PC,
    UC_ARM_REG_R0,
    UC_ARM_REG_R1,
    UC_ARM_REG_R2,
    UC_ARM_REG_R3,
    UC_ARM_REG_SP,
    UC_CPU_ARM_CORTEX_M3,
)

from parr_codegen.target.elfinfo import function_symbols
from parr_codegen.target.timing import insn_class, insn_cost

RAM_BASE = 0x20000000
RAM_SIZE = 64 * 1024
STOP_ADDR = 0x0FFF0000      # return address of every call: a page holding `b .`, never reached by real code
STACK_PAINT = 0xA5          # stack watermark pattern
STACK_REGION = 4096         # painted bytes below the initial SP
#: the caller's outgoing-argument area at the top of RAM, above every call's initial SP and never painted: the
#: fifth and later arguments (parr_ik_track's len and servo) belong to the caller's frame, not the callee's stack
ARG_AREA = 16
STACK_TOP = RAM_BASE + RAM_SIZE - ARG_AREA   # every call's SP at entry
SCRATCH = STACK_TOP - STACK_REGION - 64  # arguments passed by pointer (len[2]), clear of .data/.bss
STATE = SCRATCH - 128       # a caller-owned state passed by pointer (parr_track_t, <= 128 bytes)
CALL_TIMEOUT_US = 2_000_000  # a hang fails fast instead of stalling the bench
_ARG_REGS = (UC_ARM_REG_R0, UC_ARM_REG_R1, UC_ARM_REG_R2, UC_ARM_REG_R3)


class EmulationError(RuntimeError):
    """The emulated call faulted or did not return to the caller."""


@dataclass(frozen=True)
class _Block:
    instructions: int
    cycles: int
    end: int
    taken_extra: int  # cycles added when the block's last instruction changed the flow
    mix: tuple[tuple[str, int], ...]  # instruction classes in the block (for the bench's profile)
    addresses: tuple[int, ...] = ()   # of its instructions (the per-part profile maps them to source lines)


@dataclass
class CallResult:
    ret: int
    out: tuple[int, int]
    instructions: int
    cycles: int
    servo: int | None = None    # parr_ik_track's *servo (call(..., servo_out=True))


@dataclass
class _Tally:
    instructions: int = 0
    cycles: int = 0
    prev: _Block | None = None
    code_hooks: Counter[int] = field(default_factory=Counter)  # address -> times hooked (trace_code only)
    blocks: Counter[tuple[int, int]] = field(default_factory=Counter)


def _page_span(lo: int, hi: int, page: int = 0x1000) -> tuple[int, int]:
    start = lo & ~(page - 1)
    return start, ((hi + page - 1) & ~(page - 1)) - start


class CortexM3:
    """One ELF image loaded in unicorn's Cortex-M3; call() runs a function from a clean register state."""

    def __init__(self, elf_path: Path, trace_code: bool = False, as_flashed: bool = False):
        """as_flashed: load each segment at its load address (.data's initial values in flash, nothing in
        RAM), as a programmer would; by default segments go to their run addresses, ready to call into."""
        self.symbols = function_symbols(elf_path)
        self.uc = Uc(UC_ARCH_ARM, UC_MODE_THUMB | UC_MODE_MCLASS)
        self.uc.ctl_set_cpu_model(UC_CPU_ARM_CORTEX_M3)
        self._load(elf_path, as_flashed)
        self.uc.mem_map(STOP_ADDR, 0x1000)
        self.uc.mem_write(STOP_ADDR, b"\xfe\xe7")  # b .
        self._md = Cs(CS_ARCH_ARM, CS_MODE_THUMB | CS_MODE_MCLASS)
        self._md.detail = True
        self._cache: dict[tuple[int, int], _Block] = {}
        self._tally = _Tally()
        self.uc.hook_add(UC_HOOK_BLOCK, self._on_block)
        if trace_code:  # reference counter for tests: one callback per instruction unicorn hooks
            self.uc.hook_add(UC_HOOK_CODE, self._on_code)
        self.paint_stack()

    def _load(self, elf_path: Path, as_flashed: bool) -> None:
        with elf_path.open("rb") as fh:
            elf = ELFFile(fh)
            segs = [(s["p_paddr" if as_flashed else "p_vaddr"], s.data(), s["p_filesz" if as_flashed else "p_memsz"])
                    for s in elf.iter_segments() if s["p_type"] == "PT_LOAD" and s["p_memsz"]]
        mapped: list[tuple[int, int]] = [(RAM_BASE, RAM_SIZE)]
        self.uc.mem_map(RAM_BASE, RAM_SIZE)
        for vaddr, data, memsz in segs:
            if memsz == 0:
                continue  # .bss when flashed: nothing to program
            if vaddr < SCRATCH + 64 and vaddr + memsz > STATE:
                raise EmulationError(f"{elf_path.name}: a segment at {vaddr:#x} overlaps the scratch/stack area")
            start, size = _page_span(vaddr, vaddr + memsz)
            if not any(m <= start and start + size <= m + n for m, n in mapped):
                self.uc.mem_map(start, size)
                mapped.append((start, size))
            self.uc.mem_write(vaddr, data)

    def _decode(self, address: int, size: int) -> _Block:
        insns = list(self._md.disasm(bytes(self.uc.mem_read(address, size)), address))
        if sum(i.size for i in insns) != size:
            raise EmulationError(f"cannot decode the block at {address:#x} (+{size})")
        costs = [insn_cost(i) for i in insns]
        mix = tuple(sorted(Counter(insn_class(i) for i in insns).items()))
        return _Block(len(insns), sum(c.cycles for c in costs), address + size, costs[-1].taken_extra, mix,
                      tuple(i.address for i in insns))

    def _on_block(self, uc: Uc, address: int, size: int, _data: object) -> None:
        t = self._tally
        if t.prev is not None and t.prev.end != address:
            t.cycles += t.prev.taken_extra
        key = (address, size)
        block = self._cache.get(key)
        if block is None:
            block = self._cache[key] = self._decode(address, size)
        t.instructions += block.instructions
        t.cycles += block.cycles
        t.prev = block
        t.blocks[key] += 1

    def _on_code(self, uc: Uc, address: int, size: int, _data: object) -> None:
        self._tally.code_hooks[address] += 1

    def paint_stack(self) -> None:
        self.uc.mem_write(STACK_TOP - STACK_REGION, bytes([STACK_PAINT]) * STACK_REGION)

    def stack_high_water(self) -> int:
        """Deepest stack use below the entry SP since paint_stack(), in bytes (the first word that changed, from the
        bottom); the caller's stacked arguments sit above the entry SP (ARG_AREA) and do not count."""
        mem = bytes(self.uc.mem_read(STACK_TOP - STACK_REGION, STACK_REGION))
        untouched = len(mem) - len(mem.lstrip(bytes([STACK_PAINT])))
        if untouched == 0:
            raise EmulationError(f"stack use reached the painted limit ({STACK_REGION} bytes)")
        return STACK_REGION - (untouched & ~3)  # whole words: a pushed byte may equal the pattern

    def call(self, name: str, *args: int, out_words: tuple[int, int] = (0x5A5A5A5A, 0x5A5A5A5A),
             servo_out: bool = False) -> CallResult:
        """Call name(args..., int32_t out[2]) per the AAPCS; out starts as out_words, so untouched is visible.
        servo_out: name(args..., int32_t out[2], int32_t *servo) (parr_ik_track), *servo starting as 0x5A5A5A5A.

        A caller-owned state (parr_track_t) lives at STATE: pass STATE as an argument, read it with read_state."""
        address = self.symbols[name][0]
        uc = self.uc
        uc.mem_write(SCRATCH, struct.pack("<3I", *(w & 0xFFFFFFFF for w in (*out_words, 0x5A5A5A5A))))
        regs = [a & 0xFFFFFFFF for a in args] + [SCRATCH] + ([SCRATCH + 8] if servo_out else [])
        for reg, value in zip(_ARG_REGS, regs):
            uc.reg_write(reg, value)
        sp = STACK_TOP   # 8-byte aligned, as the AAPCS wants at a call
        if len(regs) > len(_ARG_REGS):   # AAPCS: the fifth and later arguments at [SP], in the caller's frame
            extra = regs[len(_ARG_REGS):]
            if 4 * len(extra) > ARG_AREA:
                raise EmulationError(f"{name}: {len(extra)} stacked arguments do not fit the {ARG_AREA}-byte area")
            uc.mem_write(sp, struct.pack(f"<{len(extra)}I", *extra))
        uc.reg_write(UC_ARM_REG_SP, sp)
        uc.reg_write(UC_ARM_REG_LR, STOP_ADDR | 1)
        self._tally = _Tally()
        try:
            uc.emu_start(address | 1, STOP_ADDR, timeout=CALL_TIMEOUT_US)
        except UcError as exc:
            pc = uc.reg_read(UC_ARM_REG_PC)
            raise EmulationError(f"{name}{args}: {exc} at pc={pc:#x}") from exc
        pc = uc.reg_read(UC_ARM_REG_PC)
        if pc != STOP_ADDR:
            raise EmulationError(f"{name}{args} did not return within {CALL_TIMEOUT_US} us (pc={pc:#x})")
        t = self._tally
        if t.prev is not None:
            t.cycles += t.prev.taken_extra  # the return itself
        ret = uc.reg_read(UC_ARM_REG_R0)
        out = struct.unpack("<3i", bytes(uc.mem_read(SCRATCH, 12)))
        return CallResult(ret, (out[0], out[1]), t.instructions, t.cycles, out[2] if servo_out else None)

    def write_state(self, words: list[int]) -> None:
        self.uc.mem_write(STATE, struct.pack(f"<{len(words)}I", *(w & 0xFFFFFFFF for w in words)))

    def read_state(self, n_words: int) -> list[int]:
        return list(struct.unpack(f"<{n_words}i", bytes(self.uc.mem_read(STATE, 4 * n_words))))

    def run_from_reset(self, vector_table: int, until: str | None = None, timeout_us: int = CALL_TIMEOUT_US) -> None:
        """Start as the core does out of reset (SP and PC from the vector table) and run to a function, or,
        with until=None, until a hook calls emu_stop() (an endless firmware loop)."""
        sp, reset = struct.unpack("<2I", bytes(self.uc.mem_read(vector_table, 8)))
        self.uc.reg_write(UC_ARM_REG_SP, sp)
        target = self.symbols[until][0] if until else 0xFFFFFFFE
        try:
            self.uc.emu_start(reset | 1, target, timeout=timeout_us)
        except UcError as exc:
            raise EmulationError(f"from reset: {exc} at pc={self.uc.reg_read(UC_ARM_REG_PC):#x}") from exc
        if until and self.uc.reg_read(UC_ARM_REG_PC) != target:
            raise EmulationError(f"{until} not reached from reset within {timeout_us} us")

    def last_mix(self) -> Counter[str]:
        """Executed instructions of the last call by class (ldr-literal, smull, add, ...)."""
        mix: Counter[str] = Counter()
        for key, times in self._tally.blocks.items():
            for cls, n in self._cache[key].mix:
                mix[cls] += n * times
        return mix

    def last_addresses(self) -> Counter[int]:
        """Executed instructions of the last call by address (IT-skipped ones included, as in the count)."""
        out: Counter[int] = Counter()
        for key, times in self._tally.blocks.items():
            for a in self._cache[key].addresses:
                out[a] += times
        return out

    @property
    def last_code_hooks(self) -> int:
        """Instructions seen by the per-instruction hook in the last call (trace_code=True only)."""
        return sum(self._tally.code_hooks.values())

    def last_unhooked(self) -> list[tuple[int, str, bool]]:
        """Instructions the block count includes but the code hook did not see, in the last call (trace_code
        only): (address, text, inside an IT block), once per time missed."""
        issued: Counter[int] = Counter()  # blocks may overlap (a branch into a block's middle): count by address
        text: dict[int, str] = {}
        in_it: set[int] = set()   # addresses an executed IT instruction covers
        for (address, size), times in self._tally.blocks.items():
            for insn in self._md.disasm(bytes(self.uc.mem_read(address, size)), address):
                issued[insn.address] += times
                text[insn.address] = f"{insn.mnemonic} {insn.op_str}"
                if insn.mnemonic.startswith("it"):
                    # it, itt, ite, ittt, ...: 1 + number of t/e letters. Decoded from memory, not from this block:
                    # unicorn may end a translation block inside an IT block, so the next block starts mid-way
                    n = len(insn.mnemonic) - 1
                    after = insn.address + insn.size
                    in_it.update(i.address for i in self._md.disasm(bytes(self.uc.mem_read(after, 4 * n)), after, n))
        out: list[tuple[int, str, bool]] = []
        for address in sorted(issued):
            missed = issued[address] - self._tally.code_hooks[address]
            if missed < 0:
                raise EmulationError(f"{address:#x} hooked more often than its blocks ran")
            out += [(address, text[address], address in in_it)] * missed
        return out
