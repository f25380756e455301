"""Packaging, import boundaries and the command line."""

import os
import subprocess
import sys
import zipfile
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
def test_the_wheel_ships_the_data_and_loads_a_shipped_vehicle(tmp_path):
    """The wheel a user's `pip install .` builds holds the vehicle, sizing and mission files
    and the tables, and no bare runtime/pipeline package; unpacked on its own (no checkout
    on the path), it imports and loads a shipped vehicle with the running environment's
    dependencies, however that environment was made (a venv, the system interpreter)."""
    wheels = tmp_path / "wheels"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(wheels), str(ROOT)],
                           capture_output=True, text=True, env=env)
    assert build.returncode == 0, build.stdout + build.stderr
    (wheel,) = wheels.glob("eclimb-*.whl")
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        site = tmp_path / "site"
        z.extractall(site)
    for shipped in ("eclimb/runtime/vehicles/ssto.toml", "eclimb/runtime/vehicles/f4.toml",
                    "eclimb/runtime/vehicles/ssto.sizing.toml", "eclimb/runtime/missions/ssto.toml",
                    "eclimb/tables/ssto.nc", "eclimb/tables/f4.nc", "eclimb/cli.py"):
        assert shipped in names, shipped
    tops = {n.split("/")[0] for n in names}
    assert {t for t in tops if not t.startswith("eclimb")} == set(), tops  # no bare runtime/, pipeline/
    code = ("import eclimb, pathlib, importlib.util; v = eclimb.load_vehicle('ssto'); "
            "print(pathlib.Path(eclimb.__file__).resolve()); print(v.sha256, eclimb.load_sizing('ssto').vehicle); "
            "print(eclimb.open_table('f4').attrs['vehicle']); "
            "print(importlib.util.find_spec('runtime'), importlib.util.find_spec('pipeline'))")
    env["PYTHONPATH"] = str(site)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env)
    assert out.returncode == 0, out.stderr
    where, sha, table, bare = out.stdout.strip().splitlines()
    assert Path(where).is_relative_to(site.resolve()), where  # the unpacked wheel, not the checkout
    assert sha == eclimb.load_vehicle("ssto").sha256 + " ssto"
    assert table == "f4"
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


def _readme_commands() -> list[str]:
    """The README's two commands: the first two indented lines before its first heading."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    head = text.split("\n## ", 1)[0]
    return [ln.strip() for ln in head.splitlines() if ln.startswith("    ") and ln.strip()][:2]


def test_ci_runs_the_readme_commands_in_a_fresh_venv():
    """CI sees what a new user sees: a fresh virtual environment, then the README's two
    commands as written (install + main job, install + tests)."""
    install, tests = _readme_commands()
    assert install.startswith("pip install") and "eclimb" in install, install
    assert tests.startswith("pip install") and "pytest" in tests, tests
    ci = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()]
    venv_line = next(i for i, ln in enumerate(ci) if ln.startswith("python3 -m venv"))
    activate = next(i for i, ln in enumerate(ci) if ln.startswith("source ") and ln.endswith('/bin/activate"'))
    assert venv_line < activate < ci.index(install) < ci.index(tests)


def test_sources_are_pyflakes_clean():
    """No unused import or variable, no undefined name, in the package, tests and benchmarks."""
    out = subprocess.run([sys.executable, "-m", "pyflakes", "runtime", "pipeline", "src", "tests", "benchmarks"],
                         capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stdout + out.stderr
