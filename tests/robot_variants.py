"""Robot files other than the bundled one, for the tests that must not depend on the PARR's numbers.

Each variant is a set of line replacements in the bundled robot.toml: "asymmetric" moves every joint a little
and narrows gamma's range (no symmetry for the generator to exploit: amplitude-phase fusion does not fire); in
"power_of_two_ratios" two constants round to the same integer in different Q-formats, which once made the
shared-subexpression cache return the wrong one (a 0.3 mm error under a "proven" 12 nm bound, found in review).
"""

from __future__ import annotations

from pathlib import Path

from parr_codegen.inputs.robot import DEFAULT_ROBOT

ROBOTS = {"asymmetric": {
    "r_M = [0.0, 0.0, 0.0]": "r_M = [0.5, -1.0, 2.0]",
    "B1 = [120.0, 110.0, -4.5]": "B1 = [121.3, 108.2, -4.1]",
    "B2 = [-120.0, 110.0, -4.5]": "B2 = [-118.9, 111.7, -5.2]",
    "A1 = [175.0, 80.0, -406.0]": "A1 = [176.2, 79.4, -405.3]",
    "A2 = [-175.0, 80.0, -406.0]": "A2 = [-174.1, 81.3, -407.4]",
    "gamma = [-36.0, 36.0]": "gamma = [-30.0, 33.5]",
}, "power_of_two_ratios": {
    "B1 = [120.0, 110.0, -4.5]": "B1 = [176.0, 80.0, -4.0]",
    "B2 = [-120.0, 110.0, -4.5]": "B2 = [-176.0, 80.0, -4.0]",
    "A1 = [175.0, 80.0, -406.0]": "A1 = [96.0, 192.0, -400.0]",
    "A2 = [-175.0, 80.0, -406.0]": "A2 = [-96.0, 192.0, -400.0]",
}}


def write_robot(name: str, folder: Path) -> Path:
    """folder/robot.toml: the bundled robot with the variant's replacements (each must match once)."""
    text = DEFAULT_ROBOT.read_text()
    for old, new in ROBOTS[name].items():
        assert text.count(old) == 1, f"{name}: {old!r} not in {DEFAULT_ROBOT}"
        text = text.replace(old, new)
    path = folder / "robot.toml"
    path.write_text(text)
    return path
