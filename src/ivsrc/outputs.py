"""Files written whole or not at all (ground floor; private).

Every file ivsrc writes (JSON results, recordings, figures, tables) goes
through a temporary file in the target folder and a rename, so a reader
never sees half a file and a failed write leaves the previous one intact.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import BinaryIO

from .errors import OutputPathError

__all__ = ["check_writable", "check_folder", "check_distinct", "publish", "write_text_atomic",
           "write_atomic"]


def check_writable(path: str | os.PathLike[str], name: str) -> Path:
    """Fail early, before any computation, if ``path`` cannot be written as ours.

    An output goes only to a new path or to a regular file: a symlink, a
    device, a FIFO, a socket or a folder at the path is refused (replacing it
    would destroy what is there). Writability is tested by creating (and
    removing) a temporary file in the target folder, which also holds for
    root and for read-only file systems, where ``os.access`` says yes.

    Args:
        path: The file to be written.
        name: The parameter that named it (for the error message).

    Raises:
        OutputPathError: the path is empty, names something other than a
            regular file, or its folder is missing or not writable.
    """
    if not str(path):
        raise OutputPathError(name, str(path), "is empty")
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    try:
        st = os.lstat(p)
    except (FileNotFoundError, NotADirectoryError):
        st = None
    except OSError as exc:
        raise OutputPathError(name, str(path), f"cannot be inspected: {exc.strerror}") from None
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise OutputPathError(name, str(path), f"is {_kind(st.st_mode)}, not a regular file")
    if not folder.is_dir():
        raise OutputPathError(name, str(path), f"is in a folder that does not exist ({folder})")
    _probe(folder, f".{p.name}.", name, str(path), "file path")
    return p


def _probe(folder: Path, prefix: str, name: str, shown: str, what: str) -> None:
    """Create and remove a file in ``folder``: the one test of writability that holds."""
    try:
        fd, probe = tempfile.mkstemp(prefix=prefix, suffix=".probe", dir=folder)
    except OSError as exc:
        raise OutputPathError(name, shown, f"is in a folder that is not writable ({folder}: "
                              f"{exc.strerror})", what) from None
    os.close(fd)
    os.unlink(probe)


def check_folder(path: str | os.PathLike[str], name: str) -> Path:
    """Fail early if ``path`` cannot be an output folder (an existing one, or a new one).

    Raises:
        OutputPathError: the path is empty or names something other than a
            folder, or the folder (or, for a new one, its parent) is not writable.
    """
    if not str(path):
        raise OutputPathError(name, str(path), "is empty", "folder")
    p = Path(path)
    try:
        st = os.lstat(p)
    except (FileNotFoundError, NotADirectoryError):
        st = None
    if st is not None and not stat.S_ISDIR(st.st_mode):
        raise OutputPathError(name, str(path), f"is {_kind(st.st_mode)}, not a folder", "folder")
    where = p if st is not None else (p.parent if str(p.parent) else Path("."))
    if not where.is_dir():
        raise OutputPathError(name, str(path), f"is in a folder that does not exist ({where})",
                              "folder")
    _probe(where, ".ivsrc.", name, str(path), "folder")
    return p


def check_distinct(outputs: Mapping[str, str | os.PathLike[str] | None],
                   inputs: Mapping[str, str | os.PathLike[str] | None]) -> None:
    """Refuse an output path equal to an input or to another output.

    Args:
        outputs: Name (e.g. ``"--json"``) -> output path, or None when not given.
        inputs: Name -> input path, or None.

    Raises:
        OutputPathError: two outputs are one file, or an output is an input.
    """
    seen: dict[str, str] = {}
    for name, path in inputs.items():
        if path is not None:
            seen.setdefault(os.path.realpath(path), f"the input {name}")
    for name, path in outputs.items():
        if path is None:
            continue
        real = os.path.realpath(path)
        if real in seen:
            raise OutputPathError(name, str(path), f"is {seen[real]} (it would be overwritten)")
        seen[real] = f"the output {name}"


def _kind(mode: int) -> str:
    for test, what in ((stat.S_ISLNK, "a symbolic link"), (stat.S_ISDIR, "a folder"),
                       (stat.S_ISREG, "a file"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return what
    return "not a regular file"


def publish(tmp: str, path: str | os.PathLike[str]) -> None:
    """Give a finished temporary file the usual permissions and rename it into place.

    ``mkstemp`` creates files readable by their owner only; a result file
    should get what any new file gets (0666 less the umask).
    """
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(tmp, 0o666 & ~mask)
    try:
        st = os.lstat(path)
    except (FileNotFoundError, NotADirectoryError):
        st = None
    if st is not None and not stat.S_ISREG(st.st_mode):
        os.unlink(tmp)  # something else appeared at the path meanwhile: leave it alone
        raise OutputPathError("path", str(path), f"is {_kind(st.st_mode)}, not a regular file")
    os.replace(tmp, path)


def write_text_atomic(path: str | os.PathLike[str], text: str, *, name: str = "path") -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename.

    Args:
        path: The file to write.
        text: Its whole content (UTF-8).
        name: The parameter that named ``path`` (for the error message).

    Raises:
        OutputPathError: the file cannot be written.
    """
    write_atomic(path, lambda fh: fh.write(bytes(text, "utf-8")), name=name)


def write_atomic(path: str | os.PathLike[str], write: Callable[[BinaryIO], object], *,
                 name: str = "path") -> Path:
    """Call ``write`` on a temporary file beside ``path``, then rename it into place.

    Args:
        path: The file to write.
        write: Writes the whole content into the binary file it is given.
        name: The parameter that named ``path`` (for the error message).

    Returns:
        ``path`` as a Path.

    Raises:
        OutputPathError: the file cannot be written.
    """
    p = check_writable(path, name)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent or ".")
    except OSError as exc:
        raise OutputPathError(name, str(path), f"could not be written: {exc.strerror}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        publish(tmp, p)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise OutputPathError(name, str(path),
                                  f"could not be written: {exc.strerror}") from None
        raise
    return p
