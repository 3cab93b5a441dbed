"""Opening the files a run reads (robot files, data and trajectory files, sweep specs,
CASPR models): one helper, so that every command refuses alike, before reading a byte,
what would block or exhaust it.

A FIFO would block the run forever waiting for a writer, a device such as ``/dev/zero``
never ends; both are refused by what they are (the file is opened without blocking and
looked at before anything is read). A regular file is refused where it is larger than
the reader's limit or where reading it would need more memory than the machine can
spare (:mod:`cablesim.memory`), with the size and the estimate.
"""

from __future__ import annotations

import os
import stat

from cablesim import memory

# Python's text, lines and float lists take a multiple of a file's bytes while it is read.
READ_MEMORY_FACTOR = 8


class InputRefused(ValueError):
    """An input file that is not read; ``reason`` says why, without the file's name."""

    def __init__(self, path: str, reason: str) -> None:
        self.path, self.reason = path, reason
        super().__init__(f"{path}: {reason}")


def _kind(mode: int) -> tuple[str, str]:
    """(what a non-regular file is, why it is not read)."""
    if stat.S_ISDIR(mode):
        return "a folder", "a folder has no contents to read"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)", "reading it would wait for whatever writes into it"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device", "reading it may never end"
    if stat.S_ISSOCK(mode):
        return "a socket", "it is no file to read"
    return "not a regular file", "it is no file to read"


def read_bytes(path: str | os.PathLike[str], what: str, max_bytes: int | None = None) -> bytes:
    """The bytes of the regular file ``path`` (``what`` it should be, e.g. "robot file",
    for the message), or :class:`InputRefused`: no such file, a folder, a FIFO, a
    device, a socket, larger than ``max_bytes``, more than memory allows, unreadable."""
    source = os.fspath(path)
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer; it is refused below.
        descriptor = os.open(source, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except IsADirectoryError:
        raise InputRefused(source, f"is a folder, not a {what}") from None
    except OSError as error:
        raise InputRefused(source, f"cannot be read: {error.strerror or error}") from None
    try:
        info = os.fstat(descriptor)
        if not stat.S_ISREG(info.st_mode):
            kind, why = _kind(info.st_mode)
            raise InputRefused(source, f"is {kind}, not a {what} ({why}); give a regular file")
        size = info.st_size
        if max_bytes is not None and size > max_bytes:
            raise InputRefused(source, f"is {_size(size)}, larger than the {_size(max_bytes)} a {what} "
                               "may have")
        try:
            memory.require(READ_MEMORY_FACTOR * size, f"reading this {what} ({_size(size)})",
                           "give a smaller file")
        except ValueError as error:
            raise InputRefused(source, str(error)) from None
        os.set_blocking(descriptor, True)
        chunks = []
        left = size + 1  # one byte more than it said: a file that grows is caught
        while left > 0:
            chunk = os.read(descriptor, min(left, 1 << 24))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
        if left <= 0:
            raise InputRefused(source, f"grew while it was being read (beyond {_size(size)})")
        return b"".join(chunks)
    except OSError as error:
        raise InputRefused(source, f"cannot be read: {error.strerror or error}") from None
    finally:
        os.close(descriptor)


def read_text(path: str | os.PathLike[str], what: str, max_bytes: int | None = None,
              encoding: str = "utf-8") -> str:
    """:func:`read_bytes` decoded; :class:`InputRefused` naming the first byte that is not
    ``encoding``."""
    raw = read_bytes(path, what, max_bytes)
    try:
        return raw.decode(encoding)
    except UnicodeDecodeError as error:
        raise InputRefused(os.fspath(path), f"is not UTF-8 text (byte 0x{raw[error.start]:02x} at "
                           f"offset {error.start}): a {what} is text") from None


def is_regular_file(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a regular file (following links), without opening it."""
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except (OSError, ValueError):
        return False


def _size(nbytes: float) -> str:
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{int(nbytes)} bytes"

