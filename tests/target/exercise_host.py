"""The firmware stub's exercise (firmware_stub/exercise.c) built for the host: the reference a target run is
compared with."""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from pathlib import Path


class Exercise(ctypes.Structure):
    """firmware_stub/exercise.h's exercise_t, field for field."""

    _fields_ = [("alpha", ctypes.c_int32), ("direction", ctypes.c_int32), ("remainder", ctypes.c_uint32),
                ("len", ctypes.c_int32 * 2), ("pulses", ctypes.c_int32 * 2), ("status", ctypes.c_int),
                ("outside_calibration_ticks", ctypes.c_uint32),
                ("neutral_crossings", ctypes.c_uint32), ("fault", ctypes.c_int32)]


@dataclass(frozen=True)
class HostExercise:
    """exercise.c with the committed generated C as a shared library, and the header's constants."""

    lib: ctypes.CDLL
    consts: dict[str, int]

    @classmethod
    def load(cls, so: Path, consts: dict[str, int]) -> HostExercise:
        return cls(ctypes.CDLL(str(so)), consts)

    def start(self) -> Exercise:
        ex = Exercise()
        self.lib.exercise_init(ctypes.byref(ex))
        return ex

    def tick(self, ex: Exercise) -> None:
        self.lib.exercise_tick(ctypes.byref(ex))
