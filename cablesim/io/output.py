"""Result folders that never destroy anything cablesim did not write.

Every command writes its results into a staging folder beside the target and swaps it
into place only when the whole run succeeded. The target is replaced only when it is
missing, an empty folder, or a folder that cablesim itself wrote, recognised by the
marker file :data:`MARKER` that every result folder carries; anything else is refused
with one line that says why and what to do (:class:`OutputRefused`):

* the working directory or one of its ancestors, the home folder, a filesystem root or
  a mount point;
* anything that is not a directory (a file, a device, a FIFO, a symbolic link);
* a folder holding any of the run's inputs (the robot file it just read);
* a non-empty folder without the marker, or whose marker does not parse, or that holds a
  file the marker does not list (the user's notebook beside the results) or one that
  changed since (the marker lists every file written, with its size and SHA-256).

A run stopped by an exception, Ctrl-C or SIGTERM removes its staging folder; a staging
folder left behind by a process that no longer exists (killed with SIGKILL) is removed
by the next run that writes beside it.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import signal
import stat
import tempfile
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

MARKER = "cablesim-run.json"
FORMAT_VERSION = 2  # 2: the marker lists the files written, with sizes and hashes
MAX_MARKER_BYTES = 10_000_000
_STAGING = ".{name}.partial-{pid}-"
_SWAP_SIGNALS = {signal.SIGINT, signal.SIGTERM}


class OutputRefused(ValueError):
    """The output folder is not one cablesim may replace; the message says why."""


def _refuse(path: Path, why: str, what_to_do: str = "choose a new folder name for --out") -> OutputRefused:
    return OutputRefused(f"refusing to write results to {str(path)!r}: {why}; {what_to_do}")


def check_target(out: str | os.PathLike[str], inputs: Iterable[str | os.PathLike[str]] = ()) -> Path:
    """The absolute path of the result folder ``out``, or :class:`OutputRefused` if
    writing there could destroy something that cablesim did not write."""
    text = os.fspath(out)
    if not text.strip():
        raise OutputRefused("the output folder is empty: give --out a folder name, e.g. --out results")
    given = Path(text)
    try:
        return _checked(given, inputs)
    except OSError as error:  # a name too long, a folder it may not look into, ...
        raise _refuse(given, _reason(error)) from error


def _checked(given: Path, inputs: Iterable[str | os.PathLike[str]]) -> Path:
    target = Path(os.path.abspath(given))  # lexical: a symlink must not be followed yet
    if target.is_symlink():
        raise _refuse(given, "it is a symbolic link, and replacing it would replace the link's target "
                      "for whoever uses it", "give the real folder or a new name")
    target = target.resolve()
    cwd, home = Path.cwd().resolve(), Path.home().resolve()
    if target == cwd or target in cwd.parents:
        raise _refuse(given, "it is the working directory or one of its ancestors",
                      "write into a subfolder, e.g. --out results")
    if target == home:
        raise _refuse(given, "it is the home folder")
    if target.parent == target or os.path.ismount(target):
        raise _refuse(given, "it is a filesystem root or a mount point")
    for item in inputs:
        source = Path(os.path.abspath(os.fspath(item))).resolve()
        if source == target or target in source.parents:
            raise _refuse(given, f"it holds {str(item)!r}, an input of this run",
                          "write the results somewhere else")
    if not target.exists() and not target.is_symlink():
        _creatable(given, target)
        return target
    if not target.is_dir():
        raise _refuse(given, "it exists and is not a folder")
    if not any(target.iterdir()):
        return target
    if not (target / MARKER).exists() and not (target / MARKER).is_symlink():
        raise _refuse(given, f"it is a folder that cablesim did not write (no {MARKER} in it)",
                      "choose a new folder name, or empty or remove that folder yourself")
    problem = _not_as_written(target)
    if problem is not None:
        raise _refuse(given, problem, "choose a new folder name, or move those files out of it yourself")
    return target


def _not_as_written(folder: Path) -> str | None:
    """Why ``folder`` is not exactly what cablesim wrote there (its marker lists every
    file with its size and SHA-256), or None. A file cablesim wrote that is gone is no
    loss; a file it did not write, or one changed since, would be."""
    files = _manifest(folder / MARKER)
    if files is None:
        return (f"its {MARKER} is not one cablesim wrote (it does not parse, or lists no files; "
                "cablesim before format 2 listed none), so the folder may hold files that are not "
                "cablesim's")
    foreign, changed = [], []
    for name, path in _entries(folder):
        if name == MARKER:
            continue
        entry = files.get(name)
        if entry is None or path.is_symlink() or not path.is_file():
            foreign.append(name)
        elif path.stat().st_size != entry["bytes"] or _sha256(path) != entry["sha256"]:
            changed.append(name)
    if foreign:
        return f"it holds {_listing(foreign)}, which cablesim did not write there"
    if changed:
        return f"{_listing(changed)} changed since cablesim wrote {'it' if len(changed) == 1 else 'them'}"
    return None


def _manifest(marker: Path) -> dict[str, dict[str, Any]] | None:
    """The files a marker lists ({name: {"bytes", "sha256"}}), or None if it is no marker."""
    if marker.is_symlink() or not marker.is_file() or marker.stat().st_size > MAX_MARKER_BYTES:
        return None
    try:
        document = json.loads(marker.read_bytes().decode("utf-8"))
    except (OSError, ValueError):
        return None
    files = document.get("files") if isinstance(document, dict) else None
    if not isinstance(files, dict):
        return None
    for entry in files.values():
        if not (isinstance(entry, dict) and isinstance(entry.get("bytes"), int)
                and isinstance(entry.get("sha256"), str)):
            return None
    return files


def _entries(folder: Path) -> Iterator[tuple[str, Path]]:
    """Every file, link and other non-folder below ``folder``, by its relative name
    (folders are walked, not followed through links)."""
    for root, dirs, names in os.walk(folder):
        for name in [*names, *(d for d in dirs if os.path.islink(os.path.join(root, d)))]:
            path = Path(root, name)
            yield path.relative_to(folder).as_posix(), path


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as file:
        for block in iter(lambda: file.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _listing(names: list[str], shown: int = 5) -> str:
    quoted = ", ".join(repr(name) for name in sorted(names)[:shown])
    more = f" and {len(names) - shown} more" if len(names) > shown else ""
    return quoted + more


def seal(folder: str | os.PathLike[str], provenance: dict[str, Any]) -> None:
    """Write :data:`MARKER` into ``folder``: ``provenance`` and every file the folder holds
    (name, size, SHA-256), so that a later run replaces the folder only while it holds
    exactly those files."""
    folder = Path(folder)
    files = {name: {"bytes": path.stat().st_size, "sha256": _sha256(path)}
             for name, path in sorted(_entries(folder)) if name != MARKER and path.is_file()}
    document = {"format_version": FORMAT_VERSION, **provenance, "files": files}
    write_json(folder / MARKER, document)


def _creatable(given: Path, target: Path) -> None:
    """Refuse a new folder whose path runs through something that is not a folder."""
    existing = target.parent
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise _refuse(given, f"{str(existing)!r} in its path is not a folder")


@contextlib.contextmanager
def atomic_directory(
    out: str | os.PathLike[str],
    provenance: dict[str, Any],
    inputs: Iterable[str | os.PathLike[str]] = (),
) -> Iterator[Path]:
    """A staging folder that becomes ``out`` when the block succeeds.

    ``provenance`` (the command line, version, engine, seed, ...) is written into the
    folder as :data:`MARKER`. On failure or interruption the staging folder is removed
    and ``out`` is untouched. Raises :class:`OutputRefused` (before any work) where
    ``out`` may not be replaced, and :class:`OutputRefused` naming the path and the
    reason where the file system refuses (read-only, a path through a file, ...).
    """
    target = check_target(out, inputs)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        _remove_stale_staging(target)
        staging = Path(tempfile.mkdtemp(prefix=_STAGING.format(name=target.name, pid=os.getpid()),
                                        dir=target.parent))
    except OSError as error:
        raise OutputRefused(f"cannot write results to {os.fspath(out)!r}: {_reason(error)}") from error
    try:
        staging.chmod(0o755)  # mkdtemp makes it private; results are for sharing
        seal(staging, provenance)
        yield staging
        seal(staging, provenance)  # now with every file the run wrote
        _swap(staging, target)
    except BaseException as error:
        shutil.rmtree(staging, ignore_errors=True)
        if isinstance(error, OSError):
            raise OutputRefused(f"cannot write results to {os.fspath(out)!r}: {_reason(error)}") from error
        raise


def _swap(staging: Path, target: Path) -> None:
    """Put ``staging`` where ``target`` is, with Ctrl-C and SIGTERM held off so that an
    interruption cannot fall between removing the old results and placing the new."""
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, _SWAP_SIGNALS)
    try:
        previous = None
        if target.exists():
            check_target(target)  # it may have changed while the run was going
            previous = target.with_name(f".{target.name}.previous-{staging.name.rsplit('-', 1)[-1]}")
            target.rename(previous)
        staging.rename(target)
        if previous is not None:
            shutil.rmtree(previous, ignore_errors=True)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)


def _remove_stale_staging(target: Path) -> None:
    """Staging folders of this target whose process is gone (a run killed with SIGKILL)."""
    prefix = f".{target.name}.partial-"
    for path in target.parent.glob(f"{prefix}*"):
        pid_text = path.name[len(prefix):].split("-", 1)[0]
        if pid_text.isdigit() and path.is_dir() and not path.is_symlink() and not _alive(int(pid_text)):
            shutil.rmtree(path, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: alive
        return True
    return True


def _reason(error: OSError) -> str:
    return error.strerror or str(error)


# ------------------------------------------------------------------ single files
def file_kind(mode: int) -> str:
    """What a non-regular file is, for a message."""
    for test, kind in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a device"),
                       (stat.S_ISBLK, "a device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return "not a regular file"


def check_marked_target(out: str | os.PathLike[str], marker: str, writer: str, what: str,
                        example: str = "out.txt") -> Path:
    """ValueError unless ``out`` is missing or a regular file whose first line starts with
    ``marker``: what :func:`write_marked_file` may replace (to check several targets before
    writing any)."""
    target = Path(out)
    try:
        mode: int | None = os.stat(target).st_mode
    except FileNotFoundError:
        mode = None
    except OSError as error:  # a path through a file, a loop, no permission
        raise ValueError(f"--out {target}: cannot use this path ({_reason(error)})") from error
    if mode is not None and stat.S_ISDIR(mode):
        raise ValueError(f"--out {target} is a folder; give the {what}'s path, e.g. {target / example}")
    if mode is not None and not stat.S_ISREG(mode):
        raise ValueError(f"--out {target} is {file_kind(mode)}, not a {what}; refusing to write to it")
    if mode is not None:
        try:
            with open(target, encoding="utf-8") as file:
                first = file.readline()
        except (OSError, UnicodeDecodeError) as error:
            raise ValueError(f"--out {target} exists and cannot be read as a {what} ({error}); "
                             "refusing to overwrite it") from error
        if not first.startswith(marker):
            raise ValueError(f"--out {target} exists and was not written by {writer}; "
                             "refusing to overwrite it (remove it or choose another path)")
    return target


@contextlib.contextmanager
def atomic_file(target: str | os.PathLike[str], check: Callable[[str], Any] | None = None
                ) -> Iterator[Path]:
    """A temporary path beside ``target`` (``.STEM.partial-*.SUFFIX``, so that a writer or a
    reader that goes by the suffix, as NumPy, matplotlib and ffmpeg do, treats it as the
    target) for the block to write the whole file to, by any writer. When the block
    succeeds, the file is flushed to disk, checked by ``check(path)`` if given, made
    readable by all (mkstemp makes it private) and renamed into place, so that no reader,
    crash or failure ever sees half of it; on any exception it is removed and ``target`` is
    as it was. Every file cablesim writes whole goes through here."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    descriptor, staging = tempfile.mkstemp(prefix=f".{target.stem}.partial-", suffix=target.suffix,
                                           dir=target.parent)
    os.close(descriptor)
    try:
        yield Path(staging)
        descriptor = os.open(staging, os.O_RDONLY)
        try:
            os.fsync(descriptor)  # on disk before its name says it is whole
        finally:
            os.close(descriptor)
        if check is not None:
            check(staging)
        os.chmod(staging, 0o644)
        os.replace(staging, target)
    except BaseException:
        Path(staging).unlink(missing_ok=True)
        raise


def write_atomically(target: str | os.PathLike[str], text: str, check: Callable[[str], Any] | None = None
                     ) -> Path:
    """Write ``text`` (UTF-8) to ``target`` through :func:`atomic_file`."""
    with atomic_file(target, check) as staging, open(staging, "w", encoding="utf-8", newline="") as file:
        file.write(text)
    return Path(target)


def write_arrays(target: str | os.PathLike[str], arrays: Mapping[str, Any]) -> Path:
    """``arrays`` by name as a NumPy .npz file (no pickled objects), atomically. Not
    compressed: a run's doubles shrink by a sixth under deflate, which takes 30 times as
    long to write (0.18 s of a 10 s run's 0.8 s)."""
    with atomic_file(target) as staging:
        np.savez(staging, allow_pickle=False, **arrays)
    return Path(target)


def write_json(target: str | os.PathLike[str], data: Any) -> Path:
    """``data`` as indented JSON (summary.json, the marker), atomically."""
    return write_atomically(target, json.dumps(data, indent=2) + "\n")


def write_marked_file(text: str, out: str | os.PathLike[str], marker: str, writer: str, what: str,
                      check: Callable[[str], Any] | None = None, example: str = "out.txt") -> Path:
    """Write ``text`` (whose first line starts with ``marker``) to ``out`` atomically: into
    a temporary file beside it, checked by ``check(path)`` if given, then renamed, so that a
    failure leaves neither a half-written nor an invalid file. An existing file is replaced
    only if its first line starts with ``marker`` (``writer`` wrote it); a folder, a FIFO,
    a device or any other file is refused, and every OSError becomes a ValueError that
    names ``--out`` and the reason."""
    target = check_marked_target(out, marker, writer, what, example)
    try:
        return write_atomically(target, text, check)
    except OSError as error:
        raise ValueError(f"--out {target}: cannot write the {what} ({_reason(error)})") from error
