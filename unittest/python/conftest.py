"""Shared helpers for the SPH_SLIP Python tests: a real lmp executable (this
build's, from SPH_SLIP_LMP), real MPI, and the real LAMMPS Python module."""
import os
import pathlib
import re
import subprocess

import pytest

ROOT = pathlib.Path(os.environ.get("SPH_SLIP_ROOT", pathlib.Path(__file__).resolve().parents[2]))
LMP = os.environ.get("SPH_SLIP_LMP", str(ROOT / "build" / "lammps-build" / "lmp"))
EXAMPLES = ROOT / "examples"


def run_lmp(deck, cwd, variables=None, np=1, timeout=1800):
    """Run an input deck with `lmp -in`, under mpirun for np > 1; returns stdout."""
    cmd = [LMP, "-in", str(deck), "-log", "log.lammps"]
    for k, v in (variables or {}).items():
        cmd += ["-var", str(k), str(v)]
    if np > 1:
        cmd = ["mpirun", "-np", str(np), "--oversubscribe"] + cmd
    # an explicit environment: once a test has used the LAMMPS Python module
    # in this process, MPI_Init has set Open MPI/PMIx variables at the C level
    # and a child mpirun inheriting them fails at once without a message
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PMIX", "OMPI_COMM", "OMPI_MCA_ess"))}
    res = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
    if res.returncode != 0:
        raise RuntimeError(f"lmp failed ({res.returncode}):\n{res.stdout[-3000:]}\n{res.stderr[-2000:]}")
    return res.stdout


def printed(stdout, label):
    """The number printed after `label` by a deck's `print` command."""
    m = re.findall(re.escape(label) + r"\s*([-+0-9.eE]+)", stdout)
    if not m:
        raise AssertionError(f"'{label}' not found in output")
    return float(m[-1])


@pytest.fixture
def lammps_module():
    from lammps import lammps
    lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    yield lmp
    lmp.close()


def expect_error(lmp, setup, bad, expect):
    """Run the setup commands, then the lines of bad: the last one must stop
    with a LAMMPS error whose message contains expect (the Python module keeps
    its first 100 characters)."""
    lmp.commands_list(setup)
    lines = bad.split("\n")
    lmp.commands_list(lines[:-1])
    with pytest.raises(Exception) as err:
        lmp.command(lines[-1])
    assert expect in str(err.value), str(err.value)


def cli_env():
    """This process's environment without the MPI variables that mpi4py or
    the LAMMPS module set (a child that inherits them fails at once)."""
    from sph_slip import runner
    return {k: v for k, v in os.environ.items() if not k.startswith(runner._MPI_ENV_PREFIXES)}


def run_cli(*args, cwd=None, timeout=600):
    """python3 -m sph_slip ARGS with this interpreter, output captured."""
    import sys
    return subprocess.run([sys.executable, "-m", "sph_slip", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, env=cli_env(), timeout=timeout)


def one_line_error(r, *words):
    """Exit code 2, no traceback, one line on stderr that names `words`."""
    assert r.returncode == 2, (r.returncode, r.stdout[-1000:], r.stderr[-2000:])
    assert "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ERROR: "), r.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]
