"""Interrupted and concurrent table builds (``eclimb build``; write_table is atomic).

* A build killed (SIGKILL) part-way leaves no table at ``--out`` and nothing in the
  folder that opens as one; the rerun completes and gives the table an uninterrupted
  build gives.
* A write killed while the temporary file is being written leaves no table at the
  target, and the temporary file either does not open as a table or is complete.
* Two builds to the same path at once both finish (or one fails cleanly); the file
  left is a complete table equal to an uninterrupted build, and no temporary file
  remains.

The unit of time is one ``eclimb build f4 --quick`` (synchronous scheduler), measured
here by the reference build (about 25 s on a 2-core machine); the file runs in about
four of them.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from types import SimpleNamespace

import pytest
import xarray as xr

import eclimb

BUILD = [sys.executable, "-m", "eclimb.cli", "build", "f4", "--quick", "--quiet", "--local-scheduler", "synchronous"]

#: Attributes that differ between two builds of the same table: the time and command
#: line of the build, and where open_table read it from.
UNCOMPARED_ATTRS = ("history", "path")

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs SIGKILL (POSIX)")


def _start(out: Path) -> subprocess.Popen:
    return subprocess.Popen(BUILD + ["--out", str(out)], cwd=out.parent, stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _finish(p: subprocess.Popen, timeout: float) -> tuple[int, str]:
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        raise
    return p.returncode, (out or "") + (err or "")


def _temporaries(folder: Path, name: str) -> set[str]:
    """write_table's temporary files for target ``name``: ``.<name>.<random>.tmp``."""
    return {p.name for p in folder.iterdir() if p.name.startswith(f".{name}.") and p.name.endswith(".tmp")}


def _opens_as_table(path: Path):
    try:
        return eclimb.open_table(path)
    except eclimb.TableError:
        return None


def _assert_same_table(got: xr.Dataset, want: xr.Dataset) -> None:
    xr.testing.assert_equal(got, want)
    strip = lambda attrs: {k: v for k, v in attrs.items() if k not in UNCOMPARED_ATTRS}  # noqa: E731
    assert strip(got.attrs) == strip(want.attrs)
    for name in want.variables:
        assert got[name].dtype == want[name].dtype, name


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted build in a folder of its own, and how long it took."""
    folder = tmp_path_factory.mktemp("reference")
    out = folder / "f4.nc"
    t0 = time.monotonic()
    rc, log = _finish(_start(out), timeout=900)
    seconds = time.monotonic() - t0
    assert rc == 0, log
    assert sorted(p.name for p in folder.iterdir()) == ["f4.nc"]
    print(f"\nreference build: {seconds:.1f} s")
    return SimpleNamespace(path=out, table=eclimb.open_table(out), seconds=seconds)


def test_killed_build_leaves_no_table_and_the_rerun_completes(reference, tmp_path):
    out = tmp_path / "f4.nc"
    p = _start(out)
    time.sleep(0.4 * reference.seconds)
    assert p.poll() is None, "the build finished before 40 % of the reference build's time"
    os.kill(p.pid, signal.SIGKILL)
    rc, _ = _finish(p, timeout=60)
    assert rc == -signal.SIGKILL
    assert not out.exists()
    for f in tmp_path.iterdir():
        assert f.name in _temporaries(tmp_path, out.name), f"unexpected file {f.name} after the kill"
        assert _opens_as_table(f) is None, f"{f.name} opens as a table after the kill"
    left = _temporaries(tmp_path, out.name)
    # the rerun, to completion
    rc, log = _finish(_start(out), timeout=10 * reference.seconds + 120)
    assert rc == 0, log
    _assert_same_table(eclimb.open_table(out), reference.table)
    assert _temporaries(tmp_path, out.name) == left  # the rerun leaves none of its own


WRITER = textwrap.dedent("""
    import sys
    from eclimb.pipeline.build import write_table
    from eclimb.runtime.table import open_table
    ds = open_table(sys.argv[1])
    print("ready", flush=True)
    write_table(ds, sys.argv[2])
""")


def test_killed_write_leaves_no_partial_table(reference, tmp_path):
    """SIGKILL at several moments after write_table's temporary file appears (the write
    of the f4 --quick table takes about 0.1 s)."""
    mid_write = 0
    for n, delay in enumerate((0.0, 0.002, 0.01, 0.03, 0.06)):
        folder = tmp_path / f"w{n}"
        folder.mkdir()
        out = folder / "f4.nc"
        p = subprocess.Popen([sys.executable, "-c", WRITER, str(reference.path), str(out)], stdin=subprocess.DEVNULL,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            assert p.stdout.readline().strip() == "ready", p.stderr.read()
            deadline = time.monotonic() + 60
            while not _temporaries(folder, out.name) and p.poll() is None and time.monotonic() < deadline:
                time.sleep(0.0002)
            if delay:
                time.sleep(delay)
            if p.poll() is None:
                os.kill(p.pid, signal.SIGKILL)
        finally:
            rc, log = _finish(p, timeout=60)
        assert rc in (0, -signal.SIGKILL), log
        if out.exists():  # killed after the rename: the table is complete
            _assert_same_table(eclimb.open_table(out), reference.table)
        for name in _temporaries(folder, out.name):
            ds = _opens_as_table(folder / name)
            if ds is None:
                mid_write += not out.exists()
            else:  # killed between the end of the write and the rename: complete
                _assert_same_table(ds, reference.table)
        assert {f.name for f in folder.iterdir()} <= {out.name} | _temporaries(folder, out.name)
    print(f"\n{mid_write} of 5 kills left a partial temporary file (and no table)")


def test_concurrent_builds_to_the_same_path(reference, tmp_path):
    out = tmp_path / "f4.nc"
    procs = [_start(out), _start(out)]
    results = [_finish(p, timeout=20 * reference.seconds + 120) for p in procs]
    for rc, log in results:
        # both finish; a failure must be a clean one-line error, not a traceback
        assert rc == 0 or (rc == 2 and log.startswith("eclimb: error:") and "Traceback" not in log), (rc, log)
    assert any(rc == 0 for rc, _ in results)
    print(f"\nconcurrent builds exited with {[rc for rc, _ in results]}")
    _assert_same_table(eclimb.open_table(out), reference.table)
    assert _temporaries(tmp_path, out.name) == set()
    assert [f.name for f in tmp_path.iterdir()] == [out.name]
