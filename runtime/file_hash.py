"""The sha256 of a file, hashed once per version of the file.

A file's version is its signature: device, inode, size, modification and change times
(:func:`file_signature`). A sha256 is kept for a signature only once the file has been
unchanged for :data:`SETTLED_NS` before it was hashed: a file's times are those of a
coarse clock, so a file rewritten at once (the same size, within one tick) could keep
its signature; a file that recent is hashed again at each call instead.
"""

from __future__ import annotations

import hashlib
import os
import stat
import threading
import time
from collections import OrderedDict

import xarray as xr

__all__ = ["file_signature", "settled", "file_sha256", "table_sha256"]

#: How long a file must have been unchanged for its signature to identify its content. [ns]
SETTLED_NS = 2_000_000_000

#: Hashes kept: signature -> sha256, the most recently used last.
_HASHED: "OrderedDict[tuple, str]" = OrderedDict()
_HASHED_KEPT = 64
_LOCK = threading.Lock()


def file_signature(path: str | os.PathLike) -> tuple | None:
    """``(device, inode, size, mtime_ns, ctime_ns)`` of a regular file (symbolic links
    followed), or None if ``path`` is not one."""
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return None
    if not stat.S_ISREG(st.st_mode):
        return None
    return st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns


def settled(signature: tuple | None, now_ns: int | None = None) -> bool:
    """Whether a file of this signature was last changed at least :data:`SETTLED_NS` before
    ``now_ns`` (default: now), so that any later change changes its signature."""
    if signature is None:
        return False
    now = time.time_ns() if now_ns is None else now_ns
    return max(signature[3], signature[4]) < now - SETTLED_NS


def file_sha256(path: str | os.PathLike, signature: tuple | None = None) -> str:
    """The sha256 (hexadecimal) of a regular file's content, read once per version.

    Parameters
    ----------
    path : str or path-like
    signature : tuple, optional
        The file's :func:`file_signature` if the caller has just taken it.

    Raises
    ------
    OSError
        If the file cannot be read.
    """
    sig = file_signature(path) if signature is None else signature
    with _LOCK:
        if sig is not None and sig in _HASHED:
            _HASHED.move_to_end(sig)
            return _HASHED[sig]
    start = time.time_ns()
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    sha = h.hexdigest()
    if settled(sig, start) and file_signature(path) == sig:  # unchanged while it was read
        with _LOCK:
            _HASHED[sig] = sha
            while len(_HASHED) > _HASHED_KEPT:
                _HASHED.popitem(last=False)
    return sha


def table_sha256(table: xr.Dataset) -> str:
    """The sha256 of the file a table was read from (its ``encoding["source"]``), or ""
    for a table without one (built in memory, or its file gone)."""
    src = table.encoding.get("source")
    if src and os.path.isfile(src):
        return file_sha256(src)
    return ""
