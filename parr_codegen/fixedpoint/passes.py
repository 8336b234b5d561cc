"""The optional lowering passes: each can be switched off, so the bench can show what each one buys.

Every pass keeps the bound proven (the IR derives it from what is built); switching one off gives the plain
lowering it replaces.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

#: pass name -> what it does (the CLI's --disable help and the bench's table)
DESCRIPTIONS = {
    "segments": "square roots by a table of cubic segments on the proven l^2 interval (not one long polynomial)",
    "budget": "each sin/cos at the lowest degree its sensitivity-weighted share of the error budget allows",
    "minimax": "sin/cos fitted by Remez (sin weighted by the angle), not Chebyshev; the rounded coefficients re-bounded",
    "fusion": "a cos(x) + b sin(x) = rho cos(x - psi) where SymPy finds one phase for every pair",
    "factor": "E and O nested with the fewest operations (an exhaustive search over factorings, not one Horner order)",
    "shifts": "formats chosen so products are the SMULL high word with no renormalising shift",
}


@dataclass(frozen=True)
class Passes:
    segments: bool = True
    budget: bool = True
    minimax: bool = True
    fusion: bool = True
    factor: bool = True
    shifts: bool = True

    @classmethod
    def without(cls, *names: str) -> Passes:
        unknown = [n for n in names if n not in DESCRIPTIONS]
        if unknown:
            raise ValueError(f"unknown lowering pass {', '.join(unknown)} (passes: {', '.join(DESCRIPTIONS)})")
        return replace(cls(), **{n: False for n in names})

    def disabled(self) -> tuple[str, ...]:
        return tuple(f.name for f in fields(self) if not getattr(self, f.name))


NONE = Passes(**{name: False for name in DESCRIPTIONS})
