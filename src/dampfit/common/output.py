"""Output files are never half-written and never overwritten by accident.

Every writer in dampfit goes through :func:`atomic_write`: the content goes to a temporary file
in the target folder, is flushed to disk, and is renamed over the target in one step.
"""
from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path


class OutputExistsError(FileExistsError):
    """An output exists already and overwriting it was not allowed (no ``--force``)."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def refuse_existing(*paths, force: bool = False) -> None:
    """Refuse outputs that exist already, before any long work starts.

    Checking first means nothing is computed only to be refused at the end.

    Parameters
    ----------
    *paths : str, os.PathLike or None
        The outputs; ``None`` and ``"-"`` (standard output) are skipped.
    force : bool
        Allow overwriting: nothing is refused.

    Raises
    ------
    OutputExistsError
        One of the paths exists and ``force`` is false.
    """
    for p in paths:
        if p is None or str(p) == "-":
            continue
        if Path(p).exists() and not force:
            raise OutputExistsError(f"{p}: exists already; use --force to overwrite it")


def check_writable(path: str | os.PathLike, force: bool = False) -> Path:
    """Check that a file or folder can be written at ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        The output to be written.
    force : bool
        Allow overwriting an existing ``path``.

    Returns
    -------
    Path
        ``path`` as a :class:`~pathlib.Path`.

    Raises
    ------
    OutputExistsError
        ``path`` exists and ``force`` is false.
    NotADirectoryError
        The parent, or a folder above it, is a file.
    FileNotFoundError
        The parent folder does not exist.
    PermissionError
        The parent folder is not writable.
    """
    path = Path(path)
    if path.exists() and not force:
        raise OutputExistsError(f"{path}: exists already; use --force to overwrite it")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.exists():
        # a file somewhere up the path is not a folder: say which
        for up in parent.parents:
            if up.exists() and not up.is_dir():
                raise NotADirectoryError(f"{path}: {up} is a file, not a folder")
        raise FileNotFoundError(f"{path}: the folder {parent} does not exist")
    if not parent.is_dir():
        raise NotADirectoryError(f"{path}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK):
        raise PermissionError(f"{path}: the folder {parent} is not writable")
    return path


def atomic_write(path: str | os.PathLike, data: str | bytes, force: bool = False,
                 encoding: str = "utf-8") -> Path:
    """Write ``data`` to ``path`` atomically: temporary file, fsync, then rename over ``path``.

    The temporary file is made in the target folder and removed on any error, so ``path`` is
    either its old content or the complete new content, never a part.  The file gets the usual
    mode (0666 less the umask).

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    data : str or bytes
        The content; a ``str`` is encoded with ``encoding``.
    force : bool
        Allow overwriting an existing ``path``.
    encoding : str
        Text encoding of a ``str`` ``data``.

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    OutputExistsError
        ``path`` exists and ``force`` is false.
    OSError
        The folder is missing, not a folder or not writable (see :func:`check_writable`).
    """
    path = check_writable(path, force)
    raw = data.encode(encoding) if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent or ".")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; outputs get the usual mode
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


@contextmanager
def atomic_folder(folder: str | os.PathLike, force: bool = False):
    """Write a whole output folder all or nothing (a context manager).

    The body fills the yielded temporary folder made beside ``folder``; on a normal exit it
    replaces ``folder`` (an existing one is moved aside first, then deleted).  On an error the
    temporary folder is removed and ``folder`` is left as it was.

    Parameters
    ----------
    folder : str or os.PathLike
        The output folder.
    force : bool
        Allow replacing an existing ``folder``.

    Yields
    ------
    Path
        The temporary folder to write into.

    Raises
    ------
    OutputExistsError
        ``folder`` exists and ``force`` is false.
    OSError
        The parent folder is missing, not a folder or not writable.
    """
    folder = check_writable(folder, force)
    parent = folder.parent if str(folder.parent) else Path(".")
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=parent))
    os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes 0700
    try:
        yield tmp
        if folder.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{folder.name}.old.", dir=parent))
            folder.rename(old / "x")
            tmp.rename(folder)
            shutil.rmtree(old)
        else:
            tmp.rename(folder)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
