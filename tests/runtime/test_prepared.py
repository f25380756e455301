"""Guidances kept between flights (runtime/prepared.py, runtime/file_hash.py): ``fly`` given
a table by name, by file or as an opened Dataset reuses the Guidance of an earlier call,
flies exactly as a fresh one, and never serves a table or vehicle that changed since.
"""

from __future__ import annotations

import gc
import hashlib
import os
import re
import shutil
import weakref

import numpy as np
import pytest
import xarray as xr

import eclimb
from eclimb.runtime import file_hash
from eclimb.runtime.file_hash import file_sha256, file_signature, settled
from eclimb.runtime.prepared import prepared_guidance


def _assert_same_flight(a: xr.Dataset, b: xr.Dataset) -> None:
    """The same trajectory and summary (``history`` holds the time of writing)."""
    bare_a, bare_b = a.copy(), b.copy()
    bare_a.attrs, bare_b.attrs = {}, {}
    xr.testing.assert_identical(bare_a, bare_b)
    assert {k: v for k, v in a.attrs.items() if k != "history"} == {k: v for k, v in b.attrs.items()
                                                                      if k != "history"}


@pytest.fixture
def settled_at_once(monkeypatch):
    """Files count as settled as soon as they are written (the tests write them and fly
    at once; in use a file must have been unchanged for 2 s to be kept)."""
    monkeypatch.setattr(file_hash, "SETTLED_NS", 0)


def _changed_f4(path) -> None:
    """Write to ``path`` the shipped F-4 table with its altitudes 2 % higher (a valid table
    that flies differently)."""
    table = eclimb.open_table("f4").copy(deep=True)
    table["h"] = table["h"] * 1.02
    eclimb.write_table(table, path)


@pytest.mark.parametrize("name", ["f4", "ssto"])
def test_a_kept_guidance_flies_as_a_fresh_one(name):
    mission = eclimb.default_mission(name)
    fresh = eclimb.fly(eclimb.Guidance(name), mission)
    table = eclimb.open_table(name)
    for arg in (name, name, table, table):
        _assert_same_flight(eclimb.fly(arg, mission), fresh)
    assert prepared_guidance(name) is prepared_guidance(name)
    assert prepared_guidance(table)._resolved is prepared_guidance(table)._resolved
    assert prepared_guidance(table).table is table


def test_a_changed_table_file_is_not_served_from_the_cache(tmp_path, settled_at_once):
    path = tmp_path / "f4.nc"
    shutil.copy(eclimb.open_table("f4").attrs["path"], path)
    mission = eclimb.default_mission("f4")
    first = eclimb.fly(str(path), mission)
    assert prepared_guidance(str(path)) is prepared_guidance(str(path))  # kept
    _changed_f4(path)  # replaced (a new file under the name)
    changed = eclimb.fly(str(path), mission)
    _assert_same_flight(changed, eclimb.fly(eclimb.Guidance(str(path)), mission))
    assert changed.attrs["table_sha256"] != first.attrs["table_sha256"]
    assert not np.isclose(changed.attrs["final_time"], first.attrs["final_time"], rtol=0, atol=1e-6)
    shutil.copyfile(eclimb.open_table("f4").attrs["path"], path)  # rewritten in place (the same inode)
    _assert_same_flight(eclimb.fly(str(path), mission), first)


def test_a_file_rewritten_at_once_is_hashed_again(tmp_path):
    """The same size, the modification time put back: a file that recent is never taken
    by its signature (its times are those of a coarse clock)."""
    path = tmp_path / "data.bin"
    path.write_bytes(b"a" * 1000)
    before = os.stat(path)
    assert file_sha256(path) == hashlib.sha256(b"a" * 1000).hexdigest()
    path.write_bytes(b"b" * 1000)
    os.utime(path, ns=(before.st_atime_ns, before.st_mtime_ns))
    assert file_sha256(path) == hashlib.sha256(b"b" * 1000).hexdigest()
    sig = file_signature(path)
    assert not settled(sig) and settled(sig, now_ns=max(sig[3], sig[4]) + file_hash.SETTLED_NS + 1)
    assert file_signature(tmp_path) is None and not settled(None)


def test_a_dataset_is_kept_by_identity_while_unchanged_and_not_kept_alive():
    table = eclimb.open_table("f4").copy(deep=True)
    table.encoding = {}  # as built in memory: no file
    mission = eclimb.default_mission("f4")
    first = eclimb.fly(table, mission)
    assert first.attrs["table_sha256"] == ""
    assert prepared_guidance(table)._resolved is prepared_guidance(table)._resolved
    kept = prepared_guidance(table)._resolved
    table["h"] = table["h"] * 1.02  # a variable replaced: another table
    assert prepared_guidance(table)._resolved is not kept
    _assert_same_flight(eclimb.fly(table, mission), eclimb.fly(eclimb.Guidance(table), mission))
    ref = weakref.ref(table)
    del table
    gc.collect()
    assert ref() is None


def test_a_vehicle_given_is_part_of_what_is_kept(f4, tmp_path, settled_at_once):
    gd = prepared_guidance("f4", f4)
    assert prepared_guidance("f4", f4) is gd and gd.vehicle() is f4
    other = eclimb.load_vehicle("f4")  # the same vehicle, another object
    assert prepared_guidance("f4", other).vehicle() is other
    assert prepared_guidance("f4") is not gd  # the table's own vehicle: found, not given
    copy = tmp_path / "f4.toml"
    shutil.copy(f4.source, copy)
    by_file = prepared_guidance("f4", str(copy))
    assert prepared_guidance("f4", str(copy)) is by_file and by_file.vehicle().source == str(copy)
    text, n = re.subn(r"^mach_max = \{ value = [0-9.]+", "mach_max = { value = 1.6", copy.read_text(), flags=re.M)
    assert n == 1
    copy.write_text(text)  # another vehicle now
    with pytest.raises(eclimb.TableError, match="vehicle_sha256"):
        prepared_guidance("f4", str(copy))
