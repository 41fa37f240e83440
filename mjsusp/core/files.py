"""Result files written whole or not at all: the checks of a target and the temporary-file-and-rename writes.

Kept free of heavy imports, for the modules that write files without MuJoCo (the gain cache, roads, plots).
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from mjsusp.core.errors import InputError


def output_file(path: str | Path, name: str = "") -> Path:
    """``path``, checked to be a file a result may replace: absent, or a regular file (through a symbolic link,
    the file it names: the link stays). InputError for anything else, a folder, a device such as /dev/null, a
    pipe or a dangling link, so that a rename never puts a file in its place; ``name`` (e.g. ``--out``) leads
    the message."""
    label = f"{name} {path}" if name else str(path)
    if not str(path).strip():
        raise InputError(f"{name or 'an output file'} needs a name, got {str(path)!r}")
    path = Path(path)
    try:
        status = os.stat(path)
    except FileNotFoundError:
        if path.is_symlink():
            raise InputError(f"{label} is a symbolic link to nothing ({os.readlink(path)})") from None
        return path
    except (OSError, ValueError) as error:  # ValueError: a NUL in the name
        raise InputError(f"{label} is not writable ({getattr(error, 'strerror', None) or error})") from None
    if stat.S_ISDIR(status.st_mode):
        raise InputError(f"{label} is a folder, not a file")
    if not stat.S_ISREG(status.st_mode):
        raise InputError(f"{label} is not a regular file (a device, pipe or socket): it is never replaced")
    return Path(os.path.realpath(path)) if path.is_symlink() else path


def write_atomically(path: str | Path, data: str | bytes) -> None:
    """Write ``data`` (text, as UTF-8, or bytes) to ``path`` through a temporary file in the same folder, synced,
    and a rename: a reader sees the old file or the new one, never a part.

    ``path`` must be absent or a regular file (:func:`output_file`); an OSError names ``path``.
    """
    path = output_file(path)
    temporary = write_temporary(path, lambda stream: stream.write(data), binary=isinstance(data, bytes))
    try:
        replace_file(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


def write_temporary(path: Path, fill: Callable[[IO], object], binary: bool = False) -> Path:
    """A temporary file beside ``path`` that ``fill(stream)`` wrote (a text stream, UTF-8, or with ``binary`` a
    bytes stream) and that is on the disk (synced); its mode is a new file's (mkstemp's 0600 would hide results
    from other users). An OSError names ``path``."""
    try:
        handle, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as error:
        raise _naming(error, path) from None
    temporary = Path(name)
    try:
        with os.fdopen(handle, "wb") if binary else os.fdopen(handle, "w", encoding="utf-8") as stream:
            fill(stream)
            stream.flush()
            os.fsync(stream.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)
    except BaseException as error:
        temporary.unlink(missing_ok=True)
        if isinstance(error, OSError):
            raise _naming(error, path) from None
        raise
    return temporary


def replace_file(temporary: Path, path: Path) -> None:
    """Rename ``temporary`` to ``path``; an OSError names ``path``."""
    try:
        os.replace(temporary, path)
    except OSError as error:
        raise _naming(error, path) from None


def _naming(error: OSError, path: Path) -> OSError:
    """``error`` naming ``path`` (a failed write names no file: the command line would print ``None``)."""
    return OSError(error.errno, error.strerror or str(error), str(path))


#: bytes: the largest vehicle or controller file read (a vehicle file with every key is about 2 kB; a map of a
#: thousand points a few tens of kB)
MAX_INPUT_FILE_BYTES = 1 << 20


def read_input_bytes(path: str | Path, what: str, limit: int = MAX_INPUT_FILE_BYTES) -> bytes:
    """The contents of the input file ``path``, which must be a regular file (through a link, the file it names) of
    at most ``limit`` bytes: InputError naming ``what`` (``"vehicle file"``, …) and the path for a pipe, a device, a
    socket, a folder or a larger file, read without waiting on a pipe and never past ``limit``. FileNotFoundError
    and other OSErrors propagate for the caller's own message."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)  # a named pipe opens at once instead of waiting for a writer
    try:
        descriptor = os.open(path, flags)
    except IsADirectoryError:
        raise InputError(f"{what} {path} is a folder, not a file") from None
    except ValueError as error:  # a NUL in the name
        raise InputError(f"{what} {path!r} is not a file name ({error})") from None
    with os.fdopen(descriptor, "rb") as stream:
        status = os.fstat(stream.fileno())
        if stat.S_ISDIR(status.st_mode):
            raise InputError(f"{what} {path} is a folder, not a file")
        if not stat.S_ISREG(status.st_mode):
            raise InputError(f"{what} {path} is not a regular file (a device, pipe or socket)")
        if status.st_size > limit:
            raise InputError(f"{what} {path} is {status.st_size:,} bytes, more than the {limit:,} it may be")
        contents = stream.read(limit + 1)
    if len(contents) > limit:  # it grew while it was read
        raise InputError(f"{what} {path} is more than the {limit:,} bytes it may be")
    return contents


def read_input_text(path: str | Path, what: str, limit: int = MAX_INPUT_FILE_BYTES, encoding: str = "utf-8") -> str:
    """:func:`read_input_bytes` decoded (``UnicodeDecodeError`` propagates for the caller's own message)."""
    return read_input_bytes(path, what, limit).decode(encoding)


def read_input_toml(path: str | Path, what: str, limit: int = MAX_INPUT_FILE_BYTES) -> dict:
    """The TOML input file ``path`` (:func:`read_input_bytes`'s checks) as a table; InputError naming ``what``
    (``"vehicle file"``, ``"controller file"``) and the path for a missing or unreadable file, text that is not
    UTF-8, or text that is not TOML."""
    import tomllib

    try:
        return tomllib.loads(read_input_text(path, what, limit))
    except FileNotFoundError:
        raise InputError(f"{what} not found: {path}") from None
    except OSError as error:
        raise InputError(f"cannot read {what} {path}: {error.strerror}") from None
    except UnicodeDecodeError as error:
        raise InputError(f"{what} {path} is not TOML text: byte {error.start} is not UTF-8") from None
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{what} {path} is not valid TOML: {error}") from None
