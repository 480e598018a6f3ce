"""File-system checks shared by every reader and writer of planetmodes.

* `open_regular(path, what)`: open a file for reading only if it is a regular file. The
  file is opened non-blocking and checked on the open descriptor (``fstat``), so a FIFO,
  a device (``/dev/zero``) or a directory is refused at once instead of blocking or
  reading forever, with no window between the check and the open.
* `read_regular(path, what, max_bytes)`: the whole content of such a file, refused when
  larger than `max_bytes`.
* `check_writable(path, what)`: refuse an output path before any work is done (missing
  or read-only directory, a directory in place of the file, a read-only file), so that a
  long computation does not end in an error about where to put its result.

The errors are `ConfigError`s whose path is the file name as given.
"""

from __future__ import annotations

import io
import os
import stat
from pathlib import Path

from .config import ConfigError

__all__ = ["open_regular", "read_regular", "check_writable"]


def open_regular(path, what: str) -> io.BufferedReader:
    """A binary reader of `path`, a regular file; ConfigError for anything else.

    A missing or unreadable file raises the usual `OSError` (FileNotFoundError, ...).
    """
    name = os.fspath(path)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(name, flags)
    except IsADirectoryError:
        raise ConfigError(str(name), f"is a directory, expected a {what}") from None
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise ConfigError(str(name), f"is a directory, expected a {what}")
        if not stat.S_ISREG(mode):
            kind = ("a FIFO" if stat.S_ISFIFO(mode) else "a device" if stat.S_ISCHR(mode)
                    or stat.S_ISBLK(mode) else "a socket" if stat.S_ISSOCK(mode) else "special")
            raise ConfigError(str(name), f"is {kind}, not a regular file: expected a {what}")
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_regular(path, what: str, max_bytes: int) -> bytes:
    """The content of the regular file `path`, at most `max_bytes` long (ConfigError else)."""
    with open_regular(path, what) as fh:
        data = fh.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise ConfigError(os.fspath(path), f"is larger than {max_bytes} bytes, too large for a {what}")
    return data


def check_writable(path, what: str = "output file") -> Path:
    """`path` as a Path, after checking that a file can be written there (ConfigError else)."""
    p = Path(path)
    name = os.fspath(path)
    if p.is_dir():
        raise ConfigError(name, f"is a directory, expected a {what}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ConfigError(name, f"directory {str(parent)!r} does not exist")
    if p.exists():
        if not os.access(p, os.W_OK):
            raise ConfigError(name, f"cannot write the {what}: the file is read-only")
    elif not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(name, f"cannot write the {what}: directory {str(parent)!r} is not writable")
    return p
