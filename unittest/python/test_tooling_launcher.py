"""The launcher python/sph-slip runs `-m sph_slip` with SPH_SLIP_PYTHON
(default /usr/bin/python3), whatever python3 comes first on PATH."""
import json
import os
import pathlib
import subprocess

import pytest

from sph_slip import runner

ROOT = pathlib.Path(__file__).resolve().parents[2]
LAUNCHER = ROOT / "python" / "sph-slip"


@pytest.fixture
def wrong_python(tmp_path):
    """A bin directory whose python3 (and python) is not Debian's: it fails
    like an interpreter without the lammps module and sph_slip."""
    b = tmp_path / "bin"
    b.mkdir()
    for name in ("python3", "python"):
        p = b / name
        p.write_text("#!/bin/sh\necho 'ModuleNotFoundError: wrong python3' >&2\nexit 97\n")
        p.chmod(0o755)
    return b


def _env(**kw):
    env = {k: v for k, v in os.environ.items() if not k.startswith(runner._MPI_ENV_PREFIXES)}
    env.pop("SPH_SLIP_PYTHON", None)
    env.update(kw)
    return env


def test_launcher_is_an_executable_script():
    assert LAUNCHER.is_file() and os.access(LAUNCHER, os.X_OK)
    assert LAUNCHER.read_text().startswith("#!/bin/sh")


def test_launcher_ignores_the_first_python3_on_path(wrong_python):
    env = _env(PATH=f"{wrong_python}:{os.environ['PATH']}")
    r = subprocess.run(["sh", "-c", "python3 -m sph_slip levels"], capture_output=True,
                       text=True, env=env, timeout=60)
    assert r.returncode == 97                       # the failure the launcher avoids
    r = subprocess.run([str(LAUNCHER), "levels"], capture_output=True, text=True, env=env,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[0].startswith("# level res dtfrac")
    assert "coarse" in r.stdout
    # without PYTHONPATH too: the launcher puts its own directory (python/) on it
    env.pop("PYTHONPATH", None)
    r = subprocess.run([str(LAUNCHER), "levels"], capture_output=True, text=True, env=env,
                       timeout=60)
    assert r.returncode == 0 and "coarse" in r.stdout, r.stderr


def test_launcher_through_a_symlink_on_path(tmp_path, wrong_python):
    (wrong_python / "sph-slip").symlink_to(LAUNCHER)
    env = _env(PATH=f"{wrong_python}:{os.environ['PATH']}")
    env.pop("PYTHONPATH", None)
    r = subprocess.run(["sph-slip", "levels"], capture_output=True, text=True, env=env,
                       timeout=60)
    assert r.returncode == 0 and "coarse" in r.stdout, r.stderr


def test_launcher_uses_sph_slip_python(tmp_path):
    echo = tmp_path / "echo-python"
    echo.write_text('#!/bin/sh\nprintf "%s|" "$@"\n')
    echo.chmod(0o755)
    r = subprocess.run([str(LAUNCHER), "run", "-p", "beta=1.4 x", "-o", "d"],
                       capture_output=True, text=True, env=_env(SPH_SLIP_PYTHON=str(echo)),
                       timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "-m|sph_slip|run|-p|beta=1.4 x|-o|d|"
    r = subprocess.run([str(LAUNCHER), "levels"], capture_output=True, text=True,
                       env=_env(SPH_SLIP_PYTHON=str(tmp_path / "missing")), timeout=60)
    assert r.returncode != 0 and "missing" in r.stderr


def test_launcher_runs_a_case(tmp_path, wrong_python):
    """A real (tiny) run through the launcher with the wrong python3 first on PATH."""
    env = _env(PATH=f"{wrong_python}:{os.environ['PATH']}")
    r = subprocess.run([str(LAUNCHER), "run", "-p", "res=3", "-p", "tend=0.1",
                        "-o", str(tmp_path / "c")], capture_output=True, text=True, env=env,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    res = json.loads((tmp_path / "c" / "result.json").read_text())
    assert res["status"] == "done" and res["params"] == {"res": 3, "tend": 0.1}
