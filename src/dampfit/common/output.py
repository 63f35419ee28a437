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
    """The output exists and overwriting was not allowed (``--force``)."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def refuse_existing(*paths, force: bool = False) -> None:
    """Before any long work: refuse outputs that exist already (None entries and '-' for
    stdout are skipped), so that nothing is computed only to be refused at the end."""
    for p in paths:
        if p is None or str(p) == "-":
            continue
        if Path(p).exists() and not force:
            raise OutputExistsError(f"{p}: exists already; use --force to overwrite it")


def check_writable(path: str | os.PathLike, force: bool = False) -> Path:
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
    """Write ``data`` to ``path`` atomically (temporary file + rename)."""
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
    """Write a whole output folder all or nothing: the body fills the yielded temporary folder
    beside ``folder``, which then replaces ``folder`` (refused if it exists and not ``force``).
    On an error the temporary folder is removed and ``folder`` is left as it was."""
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
