"""The Cortex-M3 target: cross-compilation, emulated runs (QEMU, unicorn) and the instruction-count bench.

Nothing here is imported by the generator; it consumes the generator's output like a firmware engineer would.
"""
