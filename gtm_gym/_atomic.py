"""The project's one atomic file writer: write a temporary file beside the target, then rename.

Every file gtm_gym and its tools write (aero tables, run directories, checkpoints, results,
plots, recordings) goes through :func:`write_atomic` (public as ``gtm_gym.write_atomic``), so
a reader sees the old file or the new one, never a partial one, and a failed write leaves no
temporary file behind.

>>> import pathlib, tempfile
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> write_atomic(d / "a" / "notes.txt", "hello\\n").read_text()
'hello\\n'
>>> write_atomic(d / "data.bin", lambda f: f.write(b"\\x00\\x01"), fsync=False).read_bytes()
b'\\x00\\x01'
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any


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


def write_atomic(
    path: str | os.PathLike,
    data_or_writer: str | bytes | bytearray | memoryview | Callable[[IO[Any]], object],
    *,
    fsync: bool = True,
    text: bool | None = None,
) -> Path:
    """Write ``path`` atomically and return it as a :class:`~pathlib.Path`.

    ``data_or_writer``: a ``str`` (written as UTF-8 text), bytes-like data, or a function
    called with the open temporary file (binary unless ``text=True``; a text file is UTF-8
    with the platform's newline translation, as ``open(path, "w")``). Missing parent
    folders are created. The file gets the permissions ``open`` would give (0666 less the
    umask). ``fsync``: flush the data and the rename to disk before returning (default;
    pass ``False`` for files that are cheap to make again, e.g. recordings, where the
    sync would dominate the cost). On any error the target is unchanged and the temporary
    file is removed.
    """
    path = Path(path)
    write: Callable[[IO[Any]], object]
    if isinstance(data_or_writer, (str, bytes, bytearray, memoryview)):
        is_text = isinstance(data_or_writer, str)
        if text is not None and bool(text) != is_text:
            raise TypeError(f"write_atomic: text={text} does not match {type(data_or_writer)}")
        payload = data_or_writer

        def write(f: IO[Any]) -> object:
            return f.write(payload)

    elif callable(data_or_writer):
        is_text, write = bool(text), data_or_writer
    else:
        raise TypeError(
            "write_atomic: data_or_writer must be str, bytes or a function of the file, "
            f"got {type(data_or_writer).__name__}"
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = temp_beside(path)
    try:
        f: IO[Any]
        with os.fdopen(fd, "w", encoding="utf-8") if is_text else os.fdopen(fd, "wb") as f:
            write(f)
            if fsync:
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    if fsync:
        _fsync_dir(path.parent)
    return path


def _fsync_dir(directory: Path) -> None:
    """Make a rename in ``directory`` durable (not every file system supports this)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
