"""Temporary files for write-then-rename (atomic) outputs."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# read once at import: os.umask can only be read by setting it, which is not thread-safe
_UMASK = _current_umask()


def temp_beside(path: Path) -> tuple[int, str]:
    """(fd, name) of a new temporary file in ``path``'s folder, to be renamed onto ``path``.

    It gets the permissions a plain ``open(path, "w")`` would (0666 less the umask), not
    ``mkstemp``'s 0600, so results renamed into place stay readable by others as usual.
    """
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.fchmod(fd, 0o666 & ~_UMASK)
    return fd, tmp
