"""Fixed-point lowering: formats, ranges and error bounds of an integer-only program (an IR of plain dataclasses)."""
