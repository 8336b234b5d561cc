"""Writing output files atomically: a reader never sees a half-written file, and a failure loses nothing."""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path


def _stage(target: Path, content: str | bytes) -> Path:
    """Write content to a temporary file beside target (fsynced, usual mode); return its path.

    An OSError names the target (or the folder in the way), never the temporary file.
    """
    for folder in (target.parent, *target.parent.parents):
        if folder.exists():
            if not folder.is_dir():
                raise NotADirectoryError(errno.ENOTDIR, "is a file, not a folder", str(folder))
            break
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as exc:
        raise type(exc)(exc.errno, exc.strerror, str(target)) from exc
    data = content.encode("utf-8") if isinstance(content, str) else content
    try:
        os.chmod(tmp, 0o666 & ~_umask())   # mkstemp makes 0600; a generated file gets the usual mode
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise type(exc)(exc.errno, exc.strerror, str(target)) from exc
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return Path(tmp)


def write_atomic(path: str | Path, content: str | bytes) -> None:
    """Write to a temporary file in the same folder, then rename over the target."""
    write_all_atomic({Path(path): content})


def write_all_atomic(files: dict[Path, str | bytes]) -> None:
    """Stage every file first, then rename them into place: a failure while writing (disk full, no permission)
    leaves every target as it was, and no temporary file behind. (Only a failing rename after a successful
    one could leave a .h and a .c of different generations; the generated .c's #error gate catches that.)"""
    staged: list[tuple[Path, Path]] = []
    try:
        for path, content in sorted(files.items()):
            staged.append((_stage(Path(path), content), Path(path)))
    except BaseException:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)
        raise
    for i, (tmp, target) in enumerate(staged):
        try:
            os.replace(tmp, target)
        except OSError as exc:
            for rest, _ in staged[i:]:
                rest.unlink(missing_ok=True)
            raise type(exc)(exc.errno, exc.strerror, str(target)) from exc


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
