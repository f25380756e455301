"""A build ended by a signal takes its worker processes with it (issue 17).

``eclimb build`` on the default local process pool, in a subprocess, on a grid that
builds in a few seconds: killed (SIGKILL), terminated (SIGTERM) or interrupted (SIGINT
to its process group, as Ctrl-C in a terminal sends it) once its workers have started.
Within a few seconds no process it started survives and the caller's pipes reach EOF
(the workers hold copies of them); SIGTERM and SIGINT end it with one line on stderr
and exit statuses 143 and 130. And the temporary file of a killed write is removed by
the next write to the same path, but not that of a write still running.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

psutil = pytest.importorskip("psutil")

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGKILL") or sys.platform == "win32", reason="POSIX signals")

#: Several seconds of building on two cores, with two worker processes, so that the last
#: signal still finds it running (a 40 x 3 grid now builds in a fraction of a second).
BUILD = [sys.executable, "-m", "eclimb.cli", "build", "f4", "--energy", "6000:22000:1000", "--mass",
         "13000:28000:7", "--quiet"]

#: Bound of every wait. [s]
TIMEOUT = 60.0


def _children(proc: psutil.Process) -> list:
    try:
        return proc.children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def _started(p: subprocess.Popen) -> list:
    """Wait until the build has started its worker processes; return them."""
    parent = psutil.Process(p.pid)
    deadline = time.monotonic() + TIMEOUT
    while time.monotonic() < deadline:
        kids = _children(parent)
        if kids:
            time.sleep(0.3)  # let the pool start the rest and hand out tasks
            return _children(parent) or kids
        assert p.poll() is None, f"the build ended before starting workers: {p.communicate()}"
        time.sleep(0.02)
    p.kill()
    raise AssertionError("no worker process within the timeout")


def test_workers_die_with_their_build(tmp_path):
    """The three builds run at once (their start-up, a few seconds of imports and checks,
    is most of the time)."""
    hows = ("SIGKILL", "SIGTERM", "SIGINT")
    procs = {}
    for how in hows:
        (tmp_path / how).mkdir()
        procs[how] = subprocess.Popen(BUILD + ["--out", str(tmp_path / how / "f4.nc")], stdin=subprocess.DEVNULL,
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                      start_new_session=True)
    workers = {}
    try:
        for how in hows:
            workers[how] = _started(procs[how])
        for how in hows:
            p = procs[how]
            sig = getattr(signal, how)
            t0 = time.monotonic()
            if how == "SIGINT":
                os.killpg(p.pid, sig)  # Ctrl-C: the whole foreground group
            else:
                os.kill(p.pid, sig)
            # the pipes reach EOF: no worker holds them open any longer
            out, err = p.communicate(timeout=15)
            eof = time.monotonic() - t0
            gone, alive = psutil.wait_procs(workers[how], timeout=5)
            assert not alive, f"workers {[w.pid for w in alive]} outlived their build ({how})"
            assert eof < 10, f"the caller's pipes reached EOF {eof:.1f} s after {how}"
            assert out == ""
            if how == "SIGKILL":
                assert p.returncode == -signal.SIGKILL
            else:
                assert "Traceback" not in err
                want = "eclimb: terminated (SIGTERM)" if how == "SIGTERM" else "eclimb: interrupted"
                assert err.splitlines() == [want], err
                assert p.returncode == (143 if how == "SIGTERM" else 130)
            assert os.listdir(tmp_path / how) == []
    finally:
        for how, p in procs.items():
            if p.poll() is None:
                p.kill()
                p.communicate()
            for w in workers.get(how, []):  # nothing of this test left behind
                try:
                    w.kill()
                except psutil.NoSuchProcess:
                    pass


# --------------------------------------------------------------------------------------
# Temporary files of killed writes

WRITER = textwrap.dedent("""
    import sys, time
    from eclimb.runtime.atomic import atomic_write

    def write(tmp):
        open(tmp, "w").write("half a table")
        print("writing", flush=True)
        time.sleep(600)

    atomic_write(sys.argv[1], write)
""")


def _temporaries(folder: Path, name: str) -> set[str]:
    return {p.name for p in folder.iterdir() if p.name.startswith(f".{name}.") and p.name.endswith(".tmp")}


class _writer:
    """A process writing ``target`` through atomic_write, stopped mid-write."""

    def __init__(self, target: Path):
        self.p = subprocess.Popen([sys.executable, "-c", WRITER, str(target)], stdout=subprocess.PIPE, text=True)
        self.pid = self.p.pid
        self.ready = False

    def _wait_ready(self):
        if not self.ready:
            assert self.p.stdout.readline().strip() == "writing"
            self.ready = True

    def kill(self):
        self._wait_ready()
        self.p.kill()

    def wait(self, timeout):
        return self.p.wait(timeout=timeout)


def test_the_next_write_removes_a_killed_writes_temporary_file(tmp_path):
    import eclimb

    target = tmp_path / "f4.nc"
    killed, running = _writer(target), _writer(target)  # running: a write still under way, its file stays
    killed.kill()
    killed.wait(timeout=TIMEOUT)
    try:
        running._wait_ready()
        mine = {name for name in _temporaries(tmp_path, target.name) if f".{killed.pid}@" in name}
        assert len(mine) == 1
        live = _temporaries(tmp_path, target.name) - mine
        assert len(live) == 1
        # others' files: another host's (the pid means nothing here), and an owner-less name
        host = socket.gethostname()
        other = {f".{target.name}.{killed.pid}@not-{host}.abcd1234.tmp", f".{target.name}.abcd1234.tmp"}
        for name in other:
            (tmp_path / name).write_text("not ours")
        eclimb.write_table(eclimb.open_table("f4"), target)
        left = _temporaries(tmp_path, target.name)
        assert left == live | other, left
        assert eclimb.open_table(target).sizes["energy"] > 1
    finally:
        running.kill()
        running.wait(timeout=TIMEOUT)
        killed.p.stdout.close()
        running.p.stdout.close()
