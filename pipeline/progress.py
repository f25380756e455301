"""A minimal progress bar on stderr, fed by dask callbacks or by completed futures.

It draws only when enabled (by default: when stderr is a terminal), so logs and
pipes stay clean.
"""

from __future__ import annotations

import sys
import time
from contextlib import contextmanager

__all__ = ["ProgressBar"]


class ProgressBar:
    """``[#####.....]  12/77 columns  8 s`` redrawn in place.

    Parameters
    ----------
    total : int
        Number of units of work.
    unit : str
        What a unit is called.
    enabled : bool
        Draw at all.
    """

    def __init__(self, total: int, unit: str, enabled: bool = True, width: int = 30, stream=None):
        self.total = max(int(total), 1)
        self.unit = unit
        self.enabled = enabled
        self.width = width
        self.done = 0
        self.stream = sys.stderr if stream is None else stream
        self.start = time.perf_counter()
        self._draw()

    def update(self, n: int = 1) -> None:
        self.done = min(self.done + n, self.total)
        self._draw()

    def _draw(self) -> None:
        if not self.enabled:
            return
        filled = int(self.width * self.done / self.total)
        elapsed = time.perf_counter() - self.start
        self.stream.write(f"\r[{'#' * filled}{'.' * (self.width - filled)}] {self.done:>4}/{self.total} "
                          f"{self.unit}  {elapsed:5.0f} s")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()

    @contextmanager
    def dask_callback(self, key_prefix: str | tuple[str, ...]):
        """Count finished tasks of a local dask compute whose keys start with ``key_prefix``."""
        from dask.callbacks import Callback

        def posttask(key, result, dsk, state, worker_id):
            name = key[0] if isinstance(key, tuple) else key
            if str(name).startswith(key_prefix):
                self.update()

        with Callback(posttask=posttask):
            yield self
