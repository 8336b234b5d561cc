"""Cortex-M3 cycle estimates per instruction, from the processor's documented timings.

Source: ARM Cortex-M3 Technical Reference Manual (r2p1), "Instruction set summary" (cycle counts). Assumptions,
stated wherever the numbers are shown: zero flash wait states; P = 2 cycles of pipeline refill per taken branch
(the manual gives 1..3); multiplies and divides at their worst case (no early termination credit); no credit for
neighbouring loads/stores that pipeline. Instructions skipped inside an IT block are costed as if executed
(most are 1-cycle ALU operations either way). So the figure is an estimate, not a measurement.
"""

from __future__ import annotations

from dataclasses import dataclass

from capstone import CsInsn
from capstone.arm import ARM_CC_AL, ARM_CC_INVALID, ARM_REG_PC

PIPELINE_REFILL = 2
LONG_MULTIPLY = {"smull": 5, "umull": 5, "smlal": 7, "umlal": 7}
CYCLE_ASSUMPTIONS = ("estimate: zero wait states, P=2 refill per taken branch, worst-case MUL/DIV, "
                     "no load/store pipelining credit")

_CONDITIONS = ("eq", "ne", "hs", "cs", "lo", "cc", "mi", "pl", "vs", "vc", "hi", "ls", "ge", "lt", "gt", "le", "al")


@dataclass(frozen=True)
class InsnCost:
    """Cycles when the instruction does not change the flow, and the extra cycles when it does."""

    cycles: int
    taken_extra: int  # 0 for instructions that never write the PC


def base_mnemonic(insn: CsInsn) -> str:
    """Mnemonic without width qualifier and IT condition suffix: 'addne.w' -> 'add'."""
    m = insn.mnemonic.split(".")[0]
    if insn.cc not in (ARM_CC_AL, ARM_CC_INVALID) and not m.startswith("it") and m[-2:] in _CONDITIONS:
        m = m[:-2]
    return m


def insn_class(insn: CsInsn) -> str:
    """A profile bucket: the base mnemonic, with PC-relative loads (literal-pool constants) told apart."""
    m = base_mnemonic(insn)
    if m == "ldr" and "[pc" in insn.op_str:
        return "ldr-literal"
    return m


def _register_count(insn: CsInsn) -> int:
    return len(insn.operands) - (1 if insn.mnemonic.startswith(("ldm", "stm")) else 0)


def insn_cost(insn: CsInsn) -> InsnCost:
    """Cycle cost of one Thumb-2 instruction on the Cortex-M3 (see the module docstring)."""
    m = base_mnemonic(insn)
    writes_pc = ARM_REG_PC in insn.regs_access()[1]
    refill = PIPELINE_REFILL if writes_pc else 0
    if m in ("b", "bl", "bx", "blx", "cbz", "cbnz"):
        # conditional ones cost 1 when not taken; BL/BX/BLX and unconditional B are always taken
        return InsnCost(1, refill)
    if m in ("tbb", "tbh"):
        return InsnCost(2, refill)
    if m in ("pop", "push", "ldm", "ldmia", "ldmdb", "stm", "stmia", "stmdb", "stmea", "ldmfd"):
        return InsnCost(1 + _register_count(insn), refill)
    if m in ("ldrd", "strd"):
        return InsnCost(3, 0)
    if m.startswith(("ldr", "str")):
        return InsnCost(2, refill)
    if m in LONG_MULTIPLY:
        return InsnCost(LONG_MULTIPLY[m], 0)
    if m in ("mla", "mls"):
        return InsnCost(2, 0)
    if m in ("sdiv", "udiv"):
        return InsnCost(12, 0)
    return InsnCost(1, refill)  # ALU, shifts, MUL, SSAT/USAT, CLZ, bit-field, IT; MOV/ADD to PC add a refill
