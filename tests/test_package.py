"""Packaging, import boundaries and the command line."""

import os
import subprocess
import sys
import venv
from pathlib import Path

import pytest

import eclimb
from eclimb.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_runtime_never_imports_dask():
    """The online half stays light: importing eclimb (and its runtime) pulls in no dask."""
    code = ("import sys, eclimb, eclimb.runtime.eom, eclimb.runtime.vehicle, eclimb.cli; "
            "bad = sorted(m for m in sys.modules if m == 'dask' or m.startswith(('dask.', 'distributed'))); "
            "print(bad); raise SystemExit(1 if bad else 0)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT.parent)
    assert out.returncode == 0, out.stdout + out.stderr


def test_runtime_does_not_import_pipeline():
    """Imports go one way: pipeline may import runtime, never the reverse."""
    for path in (ROOT / "runtime").rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        assert "pipeline" not in "\n".join(l for l in text.splitlines() if l.lstrip().startswith(("import", "from"))), path


@pytest.mark.slow
def test_non_editable_install_loads_a_shipped_vehicle(tmp_path):
    """`pip install .` into a fresh environment ships the vehicle and sizing files and no bare
    runtime/pipeline module."""
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(system_site_packages=True, with_pip=True).create(env_dir)
    py = env_dir / ("Scripts" if os.name == "nt" else "bin") / "python"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    build = subprocess.run([str(py), "-m", "pip", "install", "--no-deps", "--quiet", str(ROOT)],
                           capture_output=True, text=True, env=env)
    assert build.returncode == 0, build.stdout + build.stderr
    code = ("import eclimb, pathlib, importlib.util; v = eclimb.load_vehicle('ssto'); "
            "print(pathlib.Path(eclimb.__file__).resolve()); print(v.sha256, eclimb.load_sizing('ssto').vehicle); "
            "print(importlib.util.find_spec('runtime'), importlib.util.find_spec('pipeline'))")
    out = subprocess.run([str(py), "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env)
    assert out.returncode == 0, out.stderr
    where, sha, bare = out.stdout.strip().splitlines()
    assert Path(where).is_relative_to(env_dir.resolve()), where  # the installed copy, not the checkout
    assert sha == eclimb.load_vehicle("ssto").sha256 + " ssto"
    assert bare == "None None"


def test_cli_vehicles(capsys):
    assert main(["vehicles"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [ln.split()[0] for ln in lines] == eclimb.shipped_vehicles()
    assert "[default]" in next(ln for ln in lines if ln.startswith("ssto"))


def test_cli_vehicle_show(capsys):
    assert main(["vehicle", "show", "ssto"]) == 0
    out = capsys.readouterr().out
    for needle in ("sha256", "minimum   63502.9 kg", "rocket        LOX/LH2", "q max            95.7605 kPa",
                   "aerodynamics.lift_coefficient", "alpha"):
        assert needle in out


def test_cli_bad_vehicle_is_one_line_without_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("this is not toml at all = = =\n")
    out = subprocess.run([sys.executable, "-m", "eclimb.cli", "vehicle", "show", str(bad)],
                         capture_output=True, text=True)
    assert out.returncode == 2
    assert out.stderr.startswith("eclimb: error: ") and "not valid TOML" in out.stderr
    assert "Traceback" not in out.stderr and out.stderr.count("\n") == 1
    debug = subprocess.run([sys.executable, "-m", "eclimb.cli", "--debug", "vehicle", "show", str(bad)],
                           capture_output=True, text=True)
    assert debug.returncode != 0 and "Traceback" in debug.stderr
