"""Files written whole or not at all.

Every file the project writes for a user (a table, a trajectory, a study, a figure) goes
through :func:`atomic_write`: the content is written under a temporary name in the
destination folder, given the mode the user's umask implies (``0666 & ~umask``, as
``open`` would have created it), and renamed into place only when complete. An error or
an interrupt leaves neither a partial file under the target's name nor the temporary one
(a ``kill -9`` can leave the temporary file ``.<name>.<random>.tmp``, never the target).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

__all__ = ["atomic_write", "temporary_name_pattern"]


def temporary_name_pattern(target: str | os.PathLike) -> tuple[str, str]:
    """The (prefix, suffix) of the temporary names :func:`atomic_write` uses for ``target``."""
    return f".{Path(target).name}.", ".tmp"


def _creation_mode() -> int:
    """The mode a new regular file gets from ``open``: 0666 less the process umask."""
    umask = os.umask(0o077)  # the only portable way to read it is to set it: put it back at once
    os.umask(umask)
    return 0o666 & ~umask


def atomic_write(target: str | os.PathLike, write: Callable[[str], None]) -> Path:
    """Call ``write(temporary_path)``, then move the result onto ``target``.

    Parameters
    ----------
    target : path
        The file to create or replace. Its folder must exist.
    write : callable
        Writes the whole content to the path it is given (a new, empty file with the
        target's folder; the path ends in ``.tmp``, so a writer that infers a format from
        the name, such as matplotlib's ``savefig``, must be told the format).

    Returns
    -------
    pathlib.Path
        ``target``.

    Raises
    ------
    FileNotFoundError
        If the target's folder does not exist (nothing is written).
    """
    target = Path(target)
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(f"{str(target)!r}: folder {str(folder)!r} does not exist")
    prefix, suffix = temporary_name_pattern(target)
    fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=suffix, dir=folder)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, _creation_mode())  # mkstemp makes the file private (0600)
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return target
