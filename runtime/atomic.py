"""Files written whole or not at all.

Every file the project writes for a user (a table, a trajectory, a study, a figure) goes
through :func:`atomic_write`: the content is written under a temporary name in the
destination folder, given the mode the user's umask implies (``0666 & ~umask``, as
``open`` would have created it), and renamed into place only when complete. An error or
an interrupt leaves neither a partial file under the target's name nor the temporary one
(a ``kill -9`` can leave the temporary file ``.<name>.<random>.tmp``, never the target).

The random part begins with the writer's pid and host, ``.<name>.<pid>@<host>.<random>.tmp``,
so a later writer can tell a killed write's file from one being written:
:func:`remove_stale_temporaries` removes those of this host whose process is gone (a
live pid, another host's, or a name without an owner are left alone: a pid reused since
the kill keeps a stale file, it never removes a live one).
"""

from __future__ import annotations

import os
import socket
import tempfile
from collections.abc import Callable
from pathlib import Path

__all__ = ["atomic_write", "temporary_name_pattern", "temporary_owner", "remove_stale_temporaries"]


def temporary_name_pattern(target: str | os.PathLike) -> tuple[str, str]:
    """The (prefix, suffix) of the temporary names :func:`atomic_write` uses for ``target``."""
    return f".{Path(target).name}.", ".tmp"


def _host() -> str:
    """This host's name as it goes into a temporary name (no path separators)."""
    return socket.gethostname().replace(os.sep, "_").replace("/", "_") or "localhost"


def temporary_owner(target: str | os.PathLike, name: str) -> tuple[int, str] | None:
    """The (pid, host) recorded in ``name``, a temporary file of ``target``; None if
    ``name`` is not one or records no owner (an older one)."""
    prefix, suffix = temporary_name_pattern(target)
    if not (name.startswith(prefix) and name.endswith(suffix)):
        return None
    owner, _, rest = name[len(prefix):len(name) - len(suffix)].rpartition(".")
    pid, at, host = owner.partition("@")
    if not (at and rest and pid.isdigit() and host):
        return None
    return int(pid), host


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):  # someone else's process: alive
        return True
    return True


def remove_stale_temporaries(target: str | os.PathLike) -> list[Path]:
    """Remove the temporary files of ``target`` left by killed writes: those whose
    recorded host is this one and whose pid is no longer a process. Returns them."""
    target = Path(target)
    folder = target.parent if str(target.parent) else Path(".")
    host = _host()
    removed = []
    try:
        names = os.listdir(folder)
    except OSError:
        return removed
    for name in names:
        owner = temporary_owner(target, name)
        if owner is None or owner[1] != host or owner[0] == os.getpid() or _alive(owner[0]):
            continue
        try:
            os.unlink(folder / name)
        except FileNotFoundError:  # another writer removed it first
            continue
        except OSError:
            continue
        removed.append(folder / name)
    return removed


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
    fd, tmp = tempfile.mkstemp(prefix=f"{prefix}{os.getpid()}@{_host()}.", suffix=suffix, dir=folder)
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
