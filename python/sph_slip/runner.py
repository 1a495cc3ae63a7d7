"""Run one case of the flagship deck (examples/ellipse/in.ellipse) through the
LAMMPS Python module, in-process, in its own directory.

A case is a dict of deck variables (beta, Re, Lup, Llo, Le, X0, Y0, theta0,
res, tend, ...). The case directory receives log.lammps, traj.dat and, once
the run has finished and traj.dat has been classified, result.json (written
atomically: a temporary file renamed into place, so a result.json that exists
is always complete). A failed run writes failed.json instead and is retried
by the next sweep.

Stop criterion: the run stops at the time limit ``tend`` only (no steady-state
detection yet); result.json says so in ``stop``.
"""
import hashlib
import json
import os
import pathlib
import platform
import subprocess
import time

ROOT = pathlib.Path(os.environ.get("SPH_SLIP_ROOT", pathlib.Path(__file__).resolve().parents[2]))
DECK = ROOT / "examples" / "ellipse" / "in.ellipse"
COMMON = ROOT / "examples" / "common" / "ellipse_channel.lmp"
RESULT = "result.json"
FAILED = "failed.json"
# variables the tooling sets itself
RESERVED = {"traj", "common"}
# MPI/PMIx variables set at the C level by an MPI_Init in a parent process;
# a child that inherits them cannot initialise MPI (see unittest conftest.py)
_MPI_ENV_PREFIXES = ("PMIX", "OMPI_COMM", "OMPI_MCA_ess")


def scrub_mpi_env():
    for k in list(os.environ):
        if k.startswith(_MPI_ENV_PREFIXES):
            del os.environ[k]


def fmt(v):
    """A parameter value as a LAMMPS -var string."""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def case_id(params):
    """Stable directory name: the parameters in sorted order plus a short hash."""
    items = sorted(params.items())
    h = hashlib.sha1(json.dumps(items).encode()).hexdigest()[:8]
    label = "_".join(f"{k}{fmt(v)}" for k, v in items)
    label = "".join(ch if ch.isalnum() or ch in "._-" else "-" for ch in label)
    return f"{label[:100]}_{h}"


def code_version(root=ROOT):
    try:
        r = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty", "--tags"],
                           capture_output=True, text=True, timeout=20)
        if r.returncode == 0:
            return r.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return "unknown"


def write_json_atomic(path, data):
    path = pathlib.Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    with open(tmp, "w") as f:
        json.dump(data, f, indent=2, sort_keys=True)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def is_done(casedir):
    return (pathlib.Path(casedir) / RESULT).is_file()


def _mpi_comm():
    """The MPI world communicator when running under mpirun with >1 rank."""
    try:
        from mpi4py import MPI
    except ImportError:
        return None, 0
    comm = MPI.COMM_WORLD
    return (comm if comm.Get_size() > 1 else None), comm.Get_rank()


def run_case(params, casedir, deck=DECK, common=COMMON, use_mpi=False, classify_kw=None):
    """Run one case in `casedir`; returns the result dict (also in result.json).

    use_mpi: run on the mpi4py world communicator (call under mpirun; every
    rank must call this, rank 0 writes the files)."""
    from lammps import lammps
    from .classify import classify_traj

    bad = RESERVED & set(params)
    if bad:
        raise ValueError(f"parameters set by the runner itself: {sorted(bad)}")
    casedir = pathlib.Path(casedir).resolve()
    deck, common = pathlib.Path(deck).resolve(), pathlib.Path(common).resolve()
    comm, rank = _mpi_comm() if use_mpi else (None, 0)
    if rank == 0:
        casedir.mkdir(parents=True, exist_ok=True)
        for name in (RESULT, FAILED):
            (casedir / name).unlink(missing_ok=True)
    if comm is not None:
        comm.Barrier()
    args = ["-log", "log.lammps", "-screen", "none", "-nocite",
            "-var", "common", str(common), "-var", "traj", "traj.dat"]
    for k, v in params.items():
        args += ["-var", str(k), fmt(v)]
    base = dict(params=dict(params), case=casedir.name, deck=str(deck),
                code_version=code_version(), host=platform.node(),
                nprocs=1 if comm is None else comm.Get_size())
    cwd = os.getcwd()
    t0 = time.time()
    lmp = None
    try:
        os.chdir(casedir)
        lmp = lammps(cmdargs=args, comm=comm) if comm is not None else lammps(cmdargs=args)
        base["lammps_version"] = lmp.version()
        lmp.file(str(deck))
        steps = int(lmp.get_thermo("step"))
        sim_time = float(lmp.get_thermo("time"))
        lmp.close()
        lmp = None
        wall = time.time() - t0
        result = dict(base, status="done", stop="time_limit", steps=steps, time=sim_time,
                      wall_time=wall)
        if rank == 0:
            result["classification"] = classify_traj(casedir / "traj.dat",
                                                     **(classify_kw or {})).to_dict()
            write_json_atomic(casedir / RESULT, result)
        return result
    except Exception as e:  # noqa: BLE001 - recorded, then re-raised
        if rank == 0:
            write_json_atomic(casedir / FAILED, dict(base, status="failed", error=repr(e),
                                                     wall_time=time.time() - t0))
        raise
    finally:
        if lmp is not None:
            try:
                lmp.close()
            except Exception:  # noqa: BLE001
                pass
        os.chdir(cwd)
