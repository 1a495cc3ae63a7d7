"""Run one case of the flagship deck (examples/ellipse/in.ellipse) through the
LAMMPS Python module, in-process, in its own directory.

A case is a dict of deck variables (beta, Re, Lup, Llo, Le, X0, Y0, theta0,
res, tend, ...). The case directory receives log.lammps, traj.dat and, once
the run has finished and traj.dat has been classified, result.json (written
atomically: a temporary file renamed into place, so a result.json that exists
is always complete). A failed run writes failed.json instead and is retried
by the next sweep.

Stop criterion: without ``steady`` the run goes to the time limit ``tend``.
With ``steady=dict(window=W, tol=e)`` the deck runs the first segment of
``check`` time units (default W/2; tend = check) and the runner continues it
with ``run N pre no post no`` segments up to ``tend`` (the same trajectory as
one run: the fixes keep their stored accelerations when LAMMPS skips init); after each segment it compares the statistics of the body over the
last two windows of length W of traj.dat (see :func:`steady_state`) and stops
when they agree within ``tol``. result.json records ``stop`` = "steady" or
"time_limit", the time reached and the criterion.

Wall-time limit: ``wall_limit=S`` (seconds, whole seconds for LAMMPS) sets
LAMMPS' ``timer timeout`` before the deck is read: the run in progress ends
cleanly at the next check (every 10 steps), the deck's remaining commands
still run, and result.json records ``stop`` = "time_limit_wall" with the
time reached (classified over what was run). A trajectory too short to
classify (fewer than 3 samples of traj.dat, one every 100 steps: a very short
tend or an early wall stop) gives ``classification`` None and
``classification_error`` instead of failing the run.

Scene: after the run the runner adds to the deck's scene.json the settings
of the pair style the run used, read from the ``pair_style sph/tvf`` command
LAMMPS echoed to log.lammps after substitution (:func:`pair_settings`):
``kernel``, ``h`` (cutoff over the kernel's support in h), ``chi``, ``pb``
(when given) and ``settings_from`` = "log.lammps"; keys the deck already
wrote are kept (sph_slip.analysis reads them).

Health: result.json's ``health`` lists the findings of the package's health
check (the WARNING lines of fix sph/tvf and fix rigid/ellipse in log.lammps,
see :func:`health_findings`); an empty list means the check found nothing.

Two records, result.json here and launch.json of :mod:`sph_slip.launch`:
launch.json caches the output of an ``lmp`` process (stdout, rc, timings)
under a key of everything that run depends on, so that a bench or study
script can be re-run cheaply; it is only valid while its key is. result.json
is the outcome of a case of the flagship (classification, stop criterion,
health findings, scene settings) from an in-process LAMMPS, and the sweep's
mark of a finished case: a sweep of hundreds of cases resumes on it, in a
directory named by the parameters (:func:`case_id`). The two share one
implementation of what they have in common: atomic writes
(launch.write_json_atomic), the list of input files and their hashes
(launch.deck_files, via :func:`case_inputs`, result.json's ``inputs``; the
sweep and ``list`` run a case again when the deck or an included file has
changed since), the parsing of includes and index variables
(launch.includes, launch.index_defaults, also behind :func:`check_params`)
and the directory lock (launch.dir_lock: a second process on the same case
directory gets launch.BusyError). What launch.json keys and result.json does
not: the binary (a rebuild would run a whole sweep again; result.json
records code_version and lammps_version instead, delete it to re-run), the
environment and the stop settings (steady, wall_limit: recorded in
result.json, not compared).
"""
import contextlib
import hashlib
import math
import re
import json
import os
import pathlib
import platform
import shutil
import subprocess
import time

from . import kernels, launch, levels
from .launch import MPI_ENV_PREFIXES as _MPI_ENV_PREFIXES, ROOT, fmt, write_json_atomic  # noqa: F401

DECK = ROOT / "examples" / "ellipse" / "in.ellipse"
COMMON = ROOT / "examples" / "common" / "ellipse_channel.lmp"
RESULT = "result.json"
FAILED = "failed.json"
# variables the tooling sets itself
RESERVED = {"traj", "common"}


def scrub_mpi_env():
    for k in list(os.environ):
        if k.startswith(_MPI_ENV_PREFIXES):
            del os.environ[k]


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
    # a tree exported by git archive (a release tarball, a copy frozen for a
    # study) has no .git, but export-subst (.gitattributes) filled in this file
    try:
        commit = (pathlib.Path(root) / "python" / "sph_slip" / "COMMIT").read_text().strip()
    except OSError:
        commit = ""
    if re.fullmatch(r"[0-9a-f]{40}", commit):
        return commit[:12] + "-archive"
    return "unknown"


def case_inputs(params, casedir, deck=DECK, common=COMMON):
    """{path: sha256} of the files a case run in casedir reads: the deck,
    common and what they include (sph_slip.launch.deck_files, the list the
    launch cache keys)."""
    return launch.deck_files(deck, casedir, dict(params, common=str(common)))


def is_done(casedir, inputs=None):
    """The case has a result.json; given `inputs` (case_inputs), one
    recorded from input files of the same content (paths aside: a moved
    checkout is the same deck). A result.json without ``inputs`` (written
    before they were recorded) counts as done."""
    path = pathlib.Path(casedir) / RESULT
    if not path.is_file():
        return False
    if inputs is None:
        return True
    try:
        rec = json.loads(path.read_text())
    except (OSError, ValueError):
        return False
    return "inputs" not in rec or sorted(rec["inputs"].values()) == sorted(inputs.values())


def deck_default(deck, name):
    """The value of `variable name index value` in a deck (None if absent)."""
    m = re.search(rf"^variable\s+{re.escape(name)}\s+index\s+(\S+)", pathlib.Path(deck).read_text(), re.M)
    return m.group(1) if m else None


# any `variable NAME STYLE` (equal, string, atom, ...): names the deck computes
_ANY_VAR = re.compile(r"""(?:^|["'])[ \t]*variable\s+(\w+)\s+(\w+)""", re.M)


def deck_variables(deck=DECK, given=None, computed=None):
    """(names, complete): the index-style variables (``variable NAME index
    ...``) that a deck and the files it includes define, i.e. the names a
    case may set. ``given`` (e.g. {"common": path}, default the runner's own
    -var values) resolves ``${...}`` in include paths, relative paths are
    taken from the including file's directory. complete is False when an
    include could not be resolved or read: the names are then a subset.
    computed: a dict to fill with the other variables (equal, string, ...
    style: name -> style), which -var cannot set."""
    given = dict({"common": str(COMMON), "traj": "traj.dat"} if given is None else given)
    names, complete, seen = set(), True, set()

    def scan(path):
        nonlocal complete
        path = pathlib.Path(path).resolve()
        if path in seen:
            return
        seen.add(path)
        text = launch.strip_comments(path.read_text())
        if computed is not None:
            for name, style in _ANY_VAR.findall(text):
                if style not in ("index", "delete"):
                    computed.setdefault(name, style)
        values = launch.index_defaults(text)
        names.update(values)
        values.update(given)
        for _, target in launch.includes(text, values):
            if target is None:
                complete = False
                continue
            target = pathlib.Path(target)
            if not target.is_absolute():
                target = path.parent / target
            try:
                scan(target)
            except OSError:
                complete = False

    scan(deck)
    return names, complete


def check_params(params, deck=DECK, common=COMMON, known=None):
    """Refuse parameters the runner sets itself and names the deck (with the
    files it includes) does not define: LAMMPS would ignore them and run the
    deck's default. known: deck_variables() already computed. Raises
    ValueError listing the names the deck defines; when the deck's includes
    cannot be followed the names are not checked (they cannot be known)."""
    bad = RESERVED & set(params)
    if bad:
        raise ValueError(f"parameters set by the runner itself: {sorted(bad)}")
    names, complete = known or deck_variables(deck, {"common": str(common), "traj": "traj.dat"})
    unknown = sorted(set(params) - names)
    if not unknown or not complete:
        return
    import difflib
    computed = {}
    deck_variables(deck, {"common": str(common), "traj": "traj.dat"}, computed)
    offer = sorted(names - RESERVED, key=str.lower)

    def hint(u):
        if u in computed:
            return f"{u!r} (computed by the deck: variable {u} {computed[u]})"
        m = difflib.get_close_matches(u, offer, 1)
        return f"{u!r} (did you mean {m[0]!r}?)" if m else repr(u)
    hints = [hint(u) for u in unknown]
    raise ValueError(f"unknown deck variable{'s' if len(unknown) > 1 else ''} "
                     f"{', '.join(hints)}: {pathlib.Path(deck).name} and its includes define "
                     f"{', '.join(offer)}")


# support radius over h of the kernels of pair sph/tvf (src/SPH_SLIP/sph_kernel.h)
KERNEL_SUPPORT = kernels.SUPPORT


def pair_settings(log_text):
    """The settings of the last ``pair_style sph/tvf`` command of a LAMMPS
    log, as LAMMPS ran it (the echo after variable substitution, i.e. the
    last such line without a $): dict(rc, c, kernel, h, chi, rho0[, pb,
    delta]) with the pair style's defaults (kernel quintic, chi 0, rho0 1)
    for keywords not given; None when the log has no such command."""
    line = None
    for ln in log_text.splitlines():
        w = ln.split("#", 1)[0].split()
        if len(w) >= 2 and w[0] == "pair_style" and w[1] == "sph/tvf" and "$" not in ln:
            line = w
    if line is None:
        return None
    args = line[2:]
    out = dict(rc=float(args[0]), kernel="quintic", chi=0.0, rho0=1.0)
    # word-valued keywords (kernel, simd, simd/sum, prune auto|no) stay words
    for k, v in zip(args[1::2], args[2::2]):
        try:
            out[k] = v if k == "kernel" else float(v)
        except ValueError:
            out[k] = v
    if out["kernel"] in KERNEL_SUPPORT:
        out["h"] = out["rc"] / KERNEL_SUPPORT[out["kernel"]]
    return out


def record_scene_settings(casedir):
    """Add the pair style's settings (pair_settings of log.lammps: kernel,
    h, chi, pb) to the case's scene.json, keeping keys the deck wrote
    itself (and refusing them if they contradict the log). Returns the added
    keys (empty when there is no scene.json or no pair_style sph/tvf in the
    log)."""
    casedir = pathlib.Path(casedir)
    scene_path, log = casedir / "scene.json", casedir / "log.lammps"
    if not scene_path.is_file() or not log.is_file():
        return {}
    ps = pair_settings(log.read_text())
    if ps is None:
        return {}
    scene = json.loads(scene_path.read_text())
    # what the deck wrote must be what the pair style ran with
    for k in ("kernel", "h", "chi"):
        if k in ps and k in scene:
            same = (scene[k] == ps[k] if k == "kernel" else
                    math.isclose(float(scene[k]), float(ps[k]), rel_tol=1e-9, abs_tol=1e-12))
            if not same:
                raise ValueError(f"{scene_path}: {k} = {scene[k]!r}, but the pair style ran with "
                                 f"{ps[k]!r} (log.lammps)")
    added = {k: ps[k] for k in ("kernel", "h", "chi", "pb") if k in ps and k not in scene}
    if added:
        scene.update(added, settings_from="log.lammps")
        write_json_atomic(scene_path, scene)
    return added


def window_stats(t, y, theta, omega, omega_scale):
    """Statistics of one window compared by :func:`steady_state`: mean and
    standard deviation of Y/d, of cos 2theta and sin 2theta (the orientation
    of a body symmetric under a half turn) and the mean of Omega / omega_scale."""
    import numpy as np
    c2, s2 = np.cos(2 * theta), np.sin(2 * theta)
    return np.array([y.mean(), y.std(), c2.mean(), c2.std(), s2.mean(), s2.std(),
                     omega.mean() / omega_scale])


STAT_NAMES = ("Y_mean", "Y_std", "cos2theta_mean", "cos2theta_std", "sin2theta_mean",
              "sin2theta_std", "Omega_mean")


def _whole_turn_windows(t, theta, window, turn=math.pi):
    """For a body that turns on: bounds (t0, t1, t2) of the last two
    consecutive windows that each hold the same whole number n of half turns
    (theta crossing multiples of turn; n the number nearest to window, at
    least 2), ending at the last crossing. None, so that time windows are
    used, when there are fewer than 2n + 1 crossings, when theta goes back
    and forth over the two windows, or when the last crossing is older than
    1.5 half-turn intervals (the body has stopped turning)."""
    import numpy as np
    k = np.floor(theta / turn)
    tc = t[1:][np.diff(k) != 0]             # first sample past each crossing
    if len(tc) < 5:
        return None
    half = np.median(np.diff(tc[-5:]))
    if t[-1] - tc[-1] > 1.5 * half:
        return None
    n = max(2, int(round(window / half)))
    if len(tc) < 2 * n + 1:
        return None
    span = t >= tc[-2 * n - 1]
    steps = np.diff(k[span])
    if not (np.all(steps >= 0) or np.all(steps <= 0)):
        return None
    return tc[-2 * n - 1], tc[-n - 1], tc[-1]


def _whole_period_windows(t, y, window, min_amplitude=0.01):
    """For a body that swings (an oscillation of Y/d, e.g. rocking about an
    orientation across the centreline): bounds (t0, t1, t2) of the last two
    consecutive windows of the same whole number n of periods (upward
    crossings of Y through its median over the last 2W; n the number nearest
    to window, at least 1), ending at the last crossing. None when the swing
    is smaller than min_amplitude (in d; then nothing swings), when there are
    fewer than 2n + 1 crossings, when the periods of the last five differ
    by more than 25% from their median, or when the last crossing is older
    than 1.5 periods."""
    import numpy as np
    recent = t >= t[-1] - 2 * window
    if not recent.any() or np.ptp(y[recent]) < 2 * min_amplitude:
        return None
    yc = y - np.median(y[recent])
    up = np.flatnonzero((yc[:-1] < 0) & (yc[1:] >= 0))
    tc = t[up + 1]
    if len(tc) < 4:
        return None
    per = np.diff(tc[-6:])
    period = np.median(per)
    if not (period > 0) or np.abs(per / period - 1).max() > 0.25 or t[-1] - tc[-1] > 1.5 * period:
        return None
    n = max(1, int(round(window / period)))
    if len(tc) < 2 * n + 1:
        return None
    return tc[-2 * n - 1], tc[-n - 1], tc[-1]


def steady_state(traj, window, tol, omega_scale=1.0):
    """(steady, details) from traj.dat: steady when every statistic of
    :func:`window_stats` differs by less than tol between the windows
    [t_end - 2W, t_end - W) and [t_end - W, t_end]. Needs 2W of data (and
    at least 5 samples per window). Y/d in units of d; omega_scale e.g.
    U0/a. A body that turns on (tumbling, rolling) is compared over two
    windows of the same whole number of half turns instead, ending at the
    last crossing (:func:`_whole_turn_windows`), and one that swings back and
    forth over two windows of the same whole number of periods of Y
    (:func:`_whole_period_windows`): means over a part of a period would
    differ between the windows with the phase alone."""
    import numpy as np
    d = np.loadtxt(traj, comments="#", ndmin=2)
    if d.shape[0] < 10:
        return False, {}
    t = d[:, 0]
    if t[-1] - t[0] < 2 * window:
        return False, {}
    w2 = t >= t[-1] - window
    w1 = (t >= t[-1] - 2 * window) & ~w2
    turns = _whole_turn_windows(t, d[:, 3], window)
    if turns is None:
        turns = _whole_period_windows(t, d[:, 2], window)
    if turns is not None:
        t0, t1, t2 = turns
        w1, w2 = (t >= t0) & (t < t1), (t >= t1) & (t < t2)
    if w1.sum() < 5 or w2.sum() < 5:
        return False, {}
    cols = lambda m: (t[m], d[m, 2], d[m, 3], d[m, 6])  # noqa: E731
    s1 = window_stats(*cols(w1), omega_scale)
    s2 = window_stats(*cols(w2), omega_scale)
    diff = np.abs(s2 - s1)
    out = dict(zip(STAT_NAMES, diff.round(6).tolist()))
    if turns is not None:
        out["windows"] = [round(float(x), 6) for x in turns]
    return bool(np.all(diff < tol)), out


# the health-check lines of fix sph/tvf and fix rigid/ellipse (doc/fix_sph_tvf.rst)
_HEALTH = [
    ("density", re.compile(r"step (\d+): the fluid density deviates ([0-9.eE+-]+)% from rho0")),
    ("wall", re.compile(r"step (\d+): (\d+) fluid atom\(s\) beyond the plane of wall")),
    ("overlap", re.compile(r"step (\d+): the ellipse overlaps a wall by ([0-9.eE+-]+)")),
    ("inside", re.compile(r"step (\d+): (\d+) fluid atom\(s\) more than half a spacing inside")),
    ("boundary density", re.compile(r"step (\d+): (\d+) boundary density value\(s\) of fix sph/slip")),
]
# the fluid's field behind a density finding (fix sph/tvf since 23 Dec 2026)
_DENSITY_FIELD = re.compile(r"\((\d+) of (\d+) fluid atoms above it, rms ([0-9.eE+-]+)%\)")


def parse_health(text):
    """The health-check findings in the text of a LAMMPS log or screen output:
    a list of dict(kind, step, value, line) in order. kind: 'density' (value:
    the deviation in percent), 'wall' (fluid atoms beyond a wall plane),
    'overlap' (depth of the ellipse in a wall), 'inside' (fluid atoms inside
    the ellipse), 'boundary density' (boundary densities raised to the
    floor of fix sph/slip since the last check). A finding is repeated only
    when it has doubled. A density finding also has, when the log gives them,
    rms (the rms deviation of the fluid at that step, percent), above (fluid
    atoms above the check limit) and nfluid."""
    out = []
    for line in text.splitlines():
        if not re.match(r"(WARNING|ERROR): Fix (sph/tvf|rigid/ellipse) ", line):
            continue
        for kind, pat in _HEALTH:
            m = pat.search(line)
            if m:
                f = dict(kind=kind, step=int(m.group(1)), value=float(m.group(2)), line=line.strip())
                field = _DENSITY_FIELD.search(line) if kind == "density" else None
                if field:
                    f.update(above=int(field.group(1)), nfluid=int(field.group(2)),
                             rms=float(field.group(3)))
                out.append(f)
                break
    return out


def health_findings(logfile):
    """parse_health() of a log file; [] when there is none."""
    logfile = pathlib.Path(logfile)
    return parse_health(logfile.read_text()) if logfile.exists() else []


def locate_findings(findings, casedir, dt):
    """locate.annotate() of the density findings of a case directory (its
    traj.dat and scene.json; nothing when either is missing or unreadable);
    returns findings."""
    from . import locate
    from .classify import load_traj
    casedir = pathlib.Path(casedir)
    try:
        scene = json.loads((casedir / "scene.json").read_text())
        traj = load_traj(casedir / "traj.dat")
    except (OSError, ValueError):
        return findings
    if dt > 0 and all(k in scene for k in ("a", "b", "d", "dx", "Lx")):
        try:
            locate.annotate(findings, traj, scene, dt)
        except Exception as e:  # noqa: BLE001 - a finished case stays finished
            for f in findings:
                if f.get("kind") == "density":
                    f["locate_error"] = repr(e)
    return findings


def health_summary(findings, rms=False):
    """One word per kind for tables: 'ok', or e.g. 'density 6.23%, inside 3'
    (the largest value of each kind); with rms, the density's field at its
    largest finding too, and where its atom lies when the finding has been
    located (locate_findings): 'density 6.23% (rms 0.31%, in the gap)'."""
    if not findings:
        return "ok"
    unit = {"density": "%"}
    out = []
    for k, f in worst_findings(findings).items():
        word = f"{k} {f['value']:.3g}{unit.get(k, '')}"
        extra = []
        if rms and "rms" in f:
            extra.append(f"rms {f['rms']:.3g}%")
        if rms and "where" in f:
            extra.append(f"in the {f['where']}" if f["where"] in ("gap", "bulk") else f"at the {f['where']}")
        if extra:
            word += f" ({', '.join(extra)})"
        out.append(word)
    return ", ".join(out)


def worst_findings(findings):
    """{kind: the finding of that kind with the largest value (the first of
    equal ones)}, in the order the kinds first appear."""
    worst = {}
    for f in findings or []:
        if f["kind"] not in worst or f["value"] > worst[f["kind"]]["value"]:
            worst[f["kind"]] = f
    return worst


def density_rms(findings):
    """The fluid's rms density deviation (percent) at the largest density
    finding, or None (no finding, or a log from before the field was
    reported)."""
    return worst_findings(findings).get("density", {}).get("rms")


def _mpi_comm():
    """The MPI world communicator when running under mpirun with >1 rank."""
    try:
        from mpi4py import MPI
    except ImportError:
        return None, 0
    comm = MPI.COMM_WORLD
    return (comm if comm.Get_size() > 1 else None), comm.Get_rank()


WALL_STOP = "time_limit_wall"
_WALL_MSG = "Wall time limit reached"


def check_wall_limit(wall_limit, what="wall_limit"):
    """A wall-time limit as whole seconds (rounded up; LAMMPS' timer takes
    whole seconds), or None; ValueError unless a positive number."""
    if wall_limit is None:
        return None
    if isinstance(wall_limit, bool) or not isinstance(wall_limit, (int, float)) \
            or not math.isfinite(wall_limit) or not wall_limit > 0:
        raise ValueError(f"{what} must be a positive number of seconds, got {wall_limit!r}")
    return max(1, math.ceil(wall_limit))


def run_case(params, casedir, deck=DECK, common=COMMON, use_mpi=False, classify_kw=None,
             steady=None, resolved=False, wall_limit=None):
    """Run one case in `casedir`; returns the result dict (also in result.json).

    use_mpi: run on the mpi4py world communicator (call under mpirun; every
    rank must call this, rank 0 writes the files).
    steady: None (run to tend) or dict(window=W, tol=e[, check=c]): stop at
    steady state (module docstring).
    resolved: params already went through levels.resolve (the CLI and the
    sweep resolve level / accuracy themselves, once); otherwise it is done
    here. Names the deck does not define are refused (check_params).
    wall_limit: seconds of wall time (LAMMPS' timer timeout, counted from
    the start of LAMMPS): the run ends cleanly and result.json records stop
    "time_limit_wall" (module docstring)."""
    from lammps import lammps
    from .classify import classify_traj

    if not resolved:
        params = levels.resolve(params)    # level / accuracy -> res, dtfrac
    check_params(params, deck, common)
    wall_limit = check_wall_limit(wall_limit)
    casedir = pathlib.Path(casedir).resolve()
    deck, common = pathlib.Path(deck).resolve(), pathlib.Path(common).resolve()
    inputs = case_inputs(params, casedir, deck, common)
    comm, rank = _mpi_comm() if use_mpi else (None, 0)
    lock, busy = contextlib.ExitStack(), None
    if rank == 0:
        try:                # one process per case directory (launch.dir_lock)
            lock.enter_context(launch.dir_lock(casedir))
        except launch.BusyError as e:
            busy = str(e)
    if comm is not None:
        busy = comm.bcast(busy, root=0)
    if busy:
        raise launch.BusyError(busy)
    if rank == 0:
        casedir.mkdir(parents=True, exist_ok=True)
        for name in (RESULT, FAILED):
            (casedir / name).unlink(missing_ok=True)
    if comm is not None:
        comm.Barrier()
    args = ["-log", "log.lammps", "-screen", "none", "-nocite",
            "-var", "common", str(common), "-var", "traj", "traj.dat"]
    run_vars = dict(params)
    if steady:
        tlimit = float(params.get("tend", deck_default(deck, "tend") or 0.0))
        check = float(steady.get("check", 0.5 * float(steady["window"])))
        run_vars["tend"] = min(check, tlimit)    # the deck's own run is the first segment
    for k, v in run_vars.items():
        args += ["-var", str(k), fmt(v)]
    base = dict(params=dict(params), case=casedir.name, deck=str(deck), inputs=inputs,
                code_version=code_version(), host=platform.node(),
                nprocs=1 if comm is None else comm.Get_size())
    if wall_limit is not None:
        base["wall_limit"] = wall_limit
    cwd = os.getcwd()
    t0 = time.time()
    lmp = None
    try:
        os.chdir(casedir)
        lmp = lammps(cmdargs=args, comm=comm) if comm is not None else lammps(cmdargs=args)
        base["lammps_version"] = lmp.version()
        if wall_limit is not None:
            lmp.command(f"timer timeout {wall_limit}")
        # LAMMPS reads the deck line by line while it runs: run a copy, so
        # that editing the deck during a long sweep cannot derail a case
        shutil.copyfile(deck, casedir / "in.deck")
        lmp.file("in.deck")
        stop, details = "time_limit", {}
        if steady:
            stop, details = _run_to_steady(lmp, casedir, tlimit, steady, comm,
                                           None if wall_limit is None else t0 + wall_limit)
        steps = int(lmp.get_thermo("step"))
        sim_time = float(lmp.get_thermo("time"))
        lmp.close()
        lmp = None
        wall = time.time() - t0
        result = dict(base, status="done", stop=stop, steps=steps, time=sim_time,
                      wall_time=wall)
        if steady:
            result["steady_criterion"] = dict(steady, last_differences=details)
        if rank == 0:
            log = casedir / "log.lammps"
            # the deck's run (or the last segment) cut short by the timer;
            # a steady state found on what was run stays "steady"
            if wall_limit is not None and stop == "time_limit" and log.exists() \
                    and _WALL_MSG in log.read_text():
                result["stop"] = WALL_STOP
            try:
                result["classification"] = classify_traj(casedir / "traj.dat",
                                                         **(classify_kw or {})).to_dict()
            except ValueError as e:   # too short a trajectory (a short tend, a wall stop)
                result["classification"] = None
                result["classification_error"] = repr(e)
            result["health"] = health_findings(log)
            locate_findings(result["health"], casedir, sim_time / steps if steps else 0.0)
            result["scene_added"] = sorted(record_scene_settings(casedir))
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
        lock.close()


def _run_to_steady(lmp, casedir, tlimit, steady, comm, wall_end=None):
    """Run on in segments until steady_state() holds or the time reaches
    tlimit (or time.time() reaches wall_end: stop "time_limit_wall");
    returns (stop, last differences). Rank 0 decides, all ranks run."""
    window, tol = float(steady["window"]), float(steady["tol"])
    check = float(steady.get("check", 0.5 * window))
    dt = float(lmp.extract_global("dt"))
    scene = json.loads((casedir / "scene.json").read_text()) if (casedir / "scene.json").exists() else {}
    omega_scale = (scene.get("U0") or 1.0) / (scene.get("a") or 1.0)
    nseg = max(1, int(round(check / dt)))
    details = {}
    while True:
        ok, details = steady_state(casedir / "traj.dat", window, tol, omega_scale) \
            if (comm is None or comm.Get_rank() == 0) else (False, {})
        late = wall_end is not None and time.time() >= wall_end
        if comm is not None:
            ok, late = comm.bcast((ok, late), root=0)
        if ok:
            return "steady", details
        if late:
            return WALL_STOP, details
        n = min(nseg, int(round((tlimit - float(lmp.get_thermo("time"))) / dt)))
        if n <= 0:
            return "time_limit", details
        lmp.command(f"run {n} pre no post no")
