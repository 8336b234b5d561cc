"""The optional `target` extra: the emulator stack only `bench` needs, checked before anything imports it.

Why a check of its own: unicorn, capstone and pyelftools are large native packages that a user who only generates
C never needs, so they are an optional extra (`pip install 'parr-codegen[target]'`) and nothing imports them
until `bench` runs. Without them `bench` must say what to install (exit 2), not die in an ImportError.
"""

from __future__ import annotations

import importlib

from parr_codegen.errors import ParrError

EXTRA = "target"
#: import name -> distribution name, of every package the extra provides
MODULES = {"unicorn": "unicorn", "capstone": "capstone", "elftools": "pyelftools"}


class MissingExtraError(ParrError):
    """A command needs an optional extra that is not installed."""


def require_target_extra(command: str) -> None:
    """Import each package of the extra once; name every missing one and the install command."""
    missing = []
    for module, dist in MODULES.items():
        try:
            importlib.import_module(module)
        except ImportError:
            missing.append(dist)
    if missing:
        raise MissingExtraError(f"`{command}` needs the optional extra [{EXTRA}] ({', '.join(MODULES.values())}); "
                                f"missing: {', '.join(missing)}. Install it with: pip install 'parr-codegen[{EXTRA}]'")
