"""Files: output written atomically (a reader sees the old file or the new one, never half),
and input read as text with one clear error line."""

from __future__ import annotations

import os
from pathlib import Path

from uavplan.errors import InputError


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename."""
    import tempfile  # here: `uavplan --help` imports this module and needs no temp file

    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    handle, temporary = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    try:
        # mkstemp makes the file private (0600); the file written is the user's, with the
        # mode it had, or a new file's (0666 less the umask), as open() would give it.
        os.fchmod(handle, _mode_for(target))
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, target)
    except BaseException:
        try:
            os.unlink(temporary)
        except FileNotFoundError:
            pass
        raise


def _mode_for(target: Path) -> int:
    """The permission bits ``target`` keeps (it exists) or gets (new: 0666 less the umask)."""
    try:
        return target.stat().st_mode & 0o7777
    except OSError:
        return 0o666 & ~_umask()


def _umask() -> int:
    """The process's umask, read without changing it where the system says it (Linux), since
    setting it to read it would race with other threads creating files."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8, newlines as given) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def read_text_file(path: str | os.PathLike[str], label: str = "") -> str:
    """A whole UTF-8 text file (a Windows BOM tolerated), or one InputError line naming it:
    ``{label}{path}: cannot read: no such file`` and the like. ``label``: e.g. ``"--result: "``."""
    where = f"{label}{os.fspath(path)}"
    try:
        with open(path, encoding="utf-8-sig") as stream:
            return stream.read()
    except FileNotFoundError:
        raise InputError(f"{where}: cannot read: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{where}: cannot read: is a directory, not a file") from None
    except UnicodeDecodeError:
        raise InputError(f"{where}: not UTF-8 text") from None
    except OSError as error:
        raise InputError(f"{where}: cannot read: {error.strerror or error}") from None
