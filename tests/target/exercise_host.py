"""The firmware stub's exercise (firmware_stub/exercise.c) built for the host: the reference a target run is
compared with."""

from __future__ import annotations

import ctypes
import subprocess
from dataclasses import dataclass
from pathlib import Path

from parr_codegen.target.build import FIRMWARE_DIR, header_constants
from parr_codegen.target.toolchain import WARNINGS

#: exercise_t's fields before its parr_track_t, whose size is the generated header's PARR_TRACK_STATE_BYTES
PREFIX_FIELDS = [("alpha", ctypes.c_int32), ("direction", ctypes.c_int32), ("remainder", ctypes.c_uint32),
                 ("len", ctypes.c_int32 * 2), ("servo", ctypes.c_int32), ("pulses", ctypes.c_int32 * 2),
                 ("status", ctypes.c_int),
                 ("outside_calibration_ticks", ctypes.c_uint32),
                 ("neutral_crossings", ctypes.c_uint32), ("fault", ctypes.c_int32),
                 ("stopped", ctypes.c_int32), ("speed", ctypes.c_int32 * 2), ("pulse_rate", ctypes.c_int32 * 2),
                 ("over_speed", ctypes.c_int32)]
#: the same prefix as a struct format for a little-endian target image (g_exercise read from its RAM)
PREFIX_FORMAT = "<iiI2ii2iiIIii2i2ii"


def exercise_struct(track_bytes: int) -> type[ctypes.Structure]:
    """exercise_t field for field; parr_track_t holds int32 words (the generator checks its size at compile time)."""
    if track_bytes <= 0 or track_bytes % 4:
        raise ValueError(f"PARR_TRACK_STATE_BYTES = {track_bytes}: expected a positive multiple of 4")
    track = type("Track", (ctypes.Structure,), {"_fields_": [("words", ctypes.c_int32 * (track_bytes // 4))]})
    return type("Exercise", (ctypes.Structure,), {"_fields_": [*PREFIX_FIELDS, ("track", track)]})


@dataclass(frozen=True)
class HostExercise:
    """exercise.c with the committed generated C as a shared library, and the header's constants."""

    lib: ctypes.CDLL
    consts: dict[str, int]
    struct: type[ctypes.Structure]

    @classmethod
    def load(cls, so: Path, consts: dict[str, int]) -> HostExercise:
        return cls(ctypes.CDLL(str(so)), consts, exercise_struct(consts["TRACK_STATE_BYTES"]))

    @classmethod
    def build(cls, work: Path, gen: Path, defs: tuple[str, ...] = (), cc: str = "gcc") -> HostExercise:
        """exercise.c and the generated C as a host shared library, with the firmware's -D defines."""
        work.mkdir(parents=True, exist_ok=True)
        lib = work / "libexercise.so"
        subprocess.run([cc, "-O2", "-std=c99", *WARNINGS, "-shared", "-fPIC", f"-I{gen}", f"-I{FIRMWARE_DIR}",
                        *(f"-D{d}" for d in defs), str(FIRMWARE_DIR / "exercise.c"), str(gen / "parr_kinematics.c"),
                        "-o", str(lib)], check=True, capture_output=True, text=True)
        return cls.load(lib, header_constants(gen, work))

    def start(self) -> ctypes.Structure:
        ex = self.struct()
        self.lib.exercise_init(ctypes.byref(ex))
        return ex

    def tick(self, ex: ctypes.Structure) -> None:
        self.lib.exercise_tick(ctypes.byref(ex))
