"""Every file a command writes (build's table, fly's and close's --out and --plot) goes
through one atomic write: whole or not at all, with the mode the user's umask implies."""

from __future__ import annotations

import os
import stat

import pytest

from eclimb import cli
from eclimb.runtime.atomic import atomic_write


@pytest.fixture(params=[0o022, 0o002, 0o077])
def umask(request):
    old = os.umask(request.param)
    yield request.param
    os.umask(old)


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_atomic_write_gives_the_umask_mode_and_leaves_no_temporary(tmp_path, umask):
    target = tmp_path / "a.txt"
    atomic_write(target, lambda tmp: open(tmp, "w").write("x"))
    assert target.read_text() == "x"
    assert _mode(target) == 0o666 & ~umask
    assert os.umask(umask) == umask  # the helper put the umask back
    assert sorted(os.listdir(tmp_path)) == ["a.txt"]


def test_a_failed_write_leaves_neither_file(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")

    def boom(tmp):
        open(tmp, "w").write("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic_write(target, boom)
    assert target.read_text() == "old"  # the old file is untouched
    assert sorted(os.listdir(tmp_path)) == ["a.txt"]


def test_a_missing_folder_is_refused_before_writing(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        atomic_write(tmp_path / "no" / "a.txt", lambda tmp: None)


def test_fly_close_and_build_write_with_the_umask_mode(tmp_path, capsys):
    old = os.umask(0o027)  # neither the usual 022 nor mkstemp's private 0600
    try:
        runs = {
            "fly": (["fly", "f4", "--out", "{d}/t.csv", "--plot", "{d}/t.png"], ["t.csv", "t.png"]),
            "close": (["close", "ssto", "--K", "0,40", "--out", "{d}/c.nc"], ["c.nc"]),
            "build": (["build", "f4", "--energy", "6000:22000:12", "--mass", "15000,22000", "--out", "{d}/f4.nc",
                       "--local-scheduler", "synchronous", "--quiet"], ["f4.nc"]),
        }
        for name, (argv, made) in runs.items():
            d = tmp_path / name
            d.mkdir()
            assert cli.main([a.format(d=d) for a in argv]) == 0, name
            assert sorted(os.listdir(d)) == made, name
            for f in made:
                assert _mode(d / f) == 0o640, (name, f, oct(_mode(d / f)))
    finally:
        os.umask(old)
    capsys.readouterr()
    png = (tmp_path / "fly" / "t.png").read_bytes()
    assert png.startswith(b"\x89PNG\r\n\x1a\n")  # the format follows the target's name, not the .tmp one
