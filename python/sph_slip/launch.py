"""One way to launch an input deck with the ``lmp`` executable, and to cache
a finished run.

Every script of the repository that starts ``lmp`` (the tests' conftest, the
bench scripts, the studies in doc/studies) goes through :func:`run`::

    from sph_slip import launch
    r = launch.run("examples/taylor_green/in.taylor_green", cwd="tg",
                   variables=dict(n=40, tend=0.1), np=2, timeout=600)
    r.rc, r.stdout, r.stderr, r.wall          # return code, output, seconds

The executable (:func:`lmp_path`): the ``lmp`` argument, else
``$SPH_SLIP_LMP``, else ``build/lammps-build/lmp`` of the repository, else
``lmp`` on PATH. ``np`` > 1 runs ``mpirun -np N --oversubscribe`` (plus
``mpi_args``). The child's environment (:func:`clean_env`) is this process's
without the Open MPI / PMIx variables that an ``MPI_Init`` in this process
(the LAMMPS Python module, mpi4py) leaves behind: a child ``mpirun``
inheriting them fails at once without a message. Variables are passed as
``-var NAME VALUE`` (:func:`fmt`: booleans as 1/0, everything else as
``str``). ``timeout`` (seconds) stops the run (SIGTERM to its process group,
which mpirun passes on to its ranks, SIGKILL 10 s later); the result then
has ``timed_out`` True, ``rc`` -9 and ``TIMEOUT after N s`` appended to its
stdout.

Cache (``cache=True``): the run directory ``cwd`` receives ``launch.json``
(written atomically once lmp has ended) with the format name
(:data:`FORMAT`), the command, the variables, the sha256 of the files the
run reads (:func:`deck_files`: the deck, every variable value that names
an existing file outside the run directory, every ``include`` of the deck,
those in the branches of an ``if`` too, and ``files``), the return code,
the wall time, the CPU time (user + system of the finished children of
this process over the run: the run's own when runs are sequential), the
start time and the load average then; ``launch.stdout`` and
``launch.stderr`` hold the output. The key is the sha256 of the command,
those hashes, the size and modification time of the lmp executable and of
the liblammps beside it (a rebuild runs again) and the environment the
caller passed (``env``; os.environ itself is not keyed). A later
:func:`run` with the same key returns the stored :class:`Run` (``cached``
True) without running lmp; a changed command, variable, deck file or
binary runs again. A stored failure is reused only with
``cache_failures=True``, and never a timeout or a run interrupted by
SIGINT or SIGTERM; ``force=True`` always runs. Any run, cached or not,
removes the directory's old record first. An include whose path names a
variable that is neither passed nor an ``index`` variable of the decks
(one set by ``variable NAME string`` in the deck, say) cannot be keyed:
:func:`run` with cache=True refuses it (:class:`CacheError`) instead of
caching a run whose input it cannot see. Not keyed: files the deck reads
inside the run directory and environment variables a deck reads with
getenv. :func:`lookup` returns the cached run of a call without running
anything (None where :func:`run` would run).

One process per run directory: :func:`run` holds :func:`dir_lock` (an
flock on ``.sph_slip.lock``) while it runs; a second process that starts a
run in the same directory meanwhile gets :class:`BusyError` at once.

In-process runs of the LAMMPS Python module: the flagship's case runner
(:mod:`sph_slip.runner`, whose record is result.json; its docstring says
why that is a second record and what it shares with this one), and
:func:`instance`, the plain instance of the tests.
"""
import contextlib
from dataclasses import dataclass, field
import datetime
import fcntl
import hashlib
import json
import os
import pathlib
import platform
import re
import resource
import shutil
import signal
import subprocess
import time

ROOT = pathlib.Path(os.environ.get("SPH_SLIP_ROOT", pathlib.Path(__file__).resolve().parents[2]))
FORMAT = "sph_slip.launch/1"
CACHE = "launch.json"
LOCK = ".sph_slip.lock"
# MPI/PMIx variables set at the C level by an MPI_Init in this process; a
# child that inherits them cannot initialise MPI
MPI_ENV_PREFIXES = ("PMIX", "OMPI_COMM", "OMPI_MCA_ess")
TIMEOUT_RC = -9
INTERRUPTED = (-signal.SIGINT, -signal.SIGTERM)


class LaunchError(RuntimeError):
    """lmp ended with a non-zero return code (Run.check); the base of the
    module's other refusals."""


class CacheError(LaunchError):
    """A cached run whose inputs the key cannot follow (deck_files)."""


class BusyError(LaunchError):
    """Another process holds the run directory's lock (dir_lock)."""


def lmp_path(lmp=None):
    """The lmp executable: `lmp`, $SPH_SLIP_LMP, the repository's build, or
    lmp on PATH (in that order; the last as the bare name when not found)."""
    if lmp:
        return str(lmp)
    if os.environ.get("SPH_SLIP_LMP"):
        return os.environ["SPH_SLIP_LMP"]
    built = ROOT / "build" / "lammps-build" / "lmp"
    if built.is_file():
        return str(built)
    return shutil.which("lmp") or "lmp"


def clean_env(env=None, **extra):
    """A copy of `env` (default os.environ) without the MPI_ENV_PREFIXES
    variables, updated with `extra`."""
    env = os.environ if env is None else env
    out = {k: v for k, v in env.items() if not k.startswith(MPI_ENV_PREFIXES)}
    out.update({k: str(v) for k, v in extra.items()})
    return out


def fmt(v):
    """A value as a LAMMPS -var string: booleans 1/0, floats by repr, else str."""
    if isinstance(v, bool) or type(v).__name__ == "bool_":     # numpy's bool too
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(float(v))        # numpy 2's repr of np.float64 is 'np.float64(...)'
    return str(v)


def command(deck, variables=None, lmp=None, np=1, log="log.lammps", screen=None, echo=None,
            args=(), mpi_args=()):
    """The command line of a run (a list): [mpirun -np N --oversubscribe
    MPI_ARGS] lmp -in DECK [-log LOG] [-screen S] [-echo E] ARGS -var K V ...
    (DECK made absolute: relative to this process's directory, not the
    run's)."""
    cmd = [lmp_path(lmp), "-in", os.path.abspath(deck)]     # lmp runs in its own directory
    if log is not None:
        cmd += ["-log", str(log)]
    if screen is not None:
        cmd += ["-screen", str(screen)]
    if echo is not None:
        cmd += ["-echo", str(echo)]
    cmd += [str(a) for a in args]
    for k, v in (variables or {}).items():
        cmd += ["-var", str(k), fmt(v)]
    if int(np) > 1:
        cmd = ["mpirun", "-np", str(int(np)), "--oversubscribe", *map(str, mpi_args)] + cmd
    return cmd


@dataclass
class Run:
    """A finished (or cached) lmp run."""
    cmd: list
    cwd: str
    rc: int
    stdout: str
    stderr: str
    wall: float                 # seconds, of the run that produced the output
    cpu: float = None           # user + system seconds of the children (see run)
    started: str = ""           # UTC, ISO 8601
    load1: float = None         # the 1-minute load average at the start
    timed_out: bool = False
    cached: bool = False        # returned from launch.json without running
    key: str = ""
    files: dict = field(default_factory=dict)

    @property
    def ok(self):
        return self.rc == 0

    @property
    def output(self):
        """stdout and stderr together."""
        return self.stdout + self.stderr

    def check(self, what=None):
        """self, or LaunchError with the end of the output when rc != 0."""
        if self.rc != 0:
            raise LaunchError(f"{what or 'lmp'} failed ({self.rc}):\n{self.stdout[-3000:]}\n"
                              f"{self.stderr[-2000:]}")
        return self


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def strip_comments(text):
    """A LAMMPS input without its comments (a # outside quotes ends a line)
    and with its continuation lines (ending in &) joined."""
    out, quote, i = [], None, 0
    while i < len(text):
        if text.startswith('"""', i) and quote in (None, '"""'):
            quote = None if quote else '"""'
            out.append('"""')
            i += 3
            continue
        ch = text[i]
        if ch == "\n" and quote != '"""':
            quote = None
        elif quote is None and ch in "\"'":
            quote = ch
        elif quote == ch:
            quote = None
        elif quote is None and ch == "#":
            j = text.find("\n", i)
            i = len(text) if j < 0 else j
            continue
        out.append(ch)
        i += 1
    return re.sub(r"&[ \t]*\n", " ", "".join(out))


# `variable NAME index ...` / `include PATH` at the start of a command or of
# a quoted command (the branches of an if: if "..." then "include a.lmp")
INDEX_VAR = re.compile(r"""(?:^|["'])[ \t]*variable\s+(\w+)\s+index\s+("[^"]*"|'[^']*'|\S+)""", re.M)
INCLUDE = re.compile(r"""(?:^|["'])[ \t]*include\s+([^\s"']+)""", re.M)
_REF = re.compile(r"\$\{(\w+)\}|\$(\w)")


def index_defaults(text):
    """{name: value} of the ``variable NAME index VALUE`` commands of a deck's
    text (comments stripped), the first of each name (what -var overrides)."""
    out = {}
    for name, value in INDEX_VAR.findall(text):
        out.setdefault(name, value.strip("\"'"))
    return out


def includes(text, values):
    """The include commands of a deck's text (comments stripped), those in
    the branches of an ``if`` too, as a list of (argument, path): path the
    argument with ${NAME} / $N substituted from `values`, or None when it
    names a variable that `values` lacks. Shared by the cache key
    (:func:`deck_files`) and the runner's check of parameter names
    (sph_slip.runner.deck_variables)."""
    out = []
    for arg in INCLUDE.findall(text):
        refs = [a or b for a, b in _REF.findall(arg)]
        path = None if any(r not in values for r in refs) else \
            _REF.sub(lambda m: str(values[m.group(1) or m.group(2)]), arg)
        out.append((arg, path))
    return out


def deck_files(deck, cwd=".", variables=None, files=()):
    """The files a run reads, as {path: sha256}: the deck, the variable
    values that name existing files outside the run directory cwd
    (relative paths taken from cwd, as lmp sees them; a file inside cwd is
    taken as an output of the run, e.g. out=profile.dump, and left out:
    name an input there in `files`), the deck's include files (at the start
    of a line and in the branches of an ``if``, every branch's; the path
    substituted from `variables`, else from the decks' own ``variable NAME
    index`` defaults; followed recursively) and `files`. Files the deck
    reads otherwise (read_restart, read_data, ...) count only when named in
    `files` or by a variable. CacheError when an include's path names a
    variable that is neither passed nor an index variable of the decks
    read (a string or equal variable, say): the key cannot follow it."""
    cwd = pathlib.Path(cwd)
    inside = cwd.resolve()
    variables = {str(k): fmt(v) for k, v in (variables or {}).items()}
    values = dict(variables)               # -var wins over the decks' index defaults
    out, todo = {}, [pathlib.Path(os.path.abspath(deck))] + [pathlib.Path(os.path.abspath(f))
                                                             for f in files]
    for v in variables.values():
        if not v or "\n" in v or len(v) >= 4096:
            continue
        p = pathlib.Path(v) if os.path.isabs(v) else cwd / v
        if p.is_file() and inside not in p.resolve().parents:
            todo.append(p)
    while todo:
        p = todo.pop(0)
        p = p if p.is_absolute() else cwd / p
        p = p.resolve()
        if str(p) in out or not p.is_file():
            continue
        out[str(p)] = sha256(p)
        try:
            text = strip_comments(p.read_text())
        except (OSError, UnicodeDecodeError):
            continue
        for k, v in index_defaults(text).items():
            values.setdefault(k, v)
        for arg, inc in includes(text, values):
            if inc is None:
                missing = sorted({a or b for a, b in _REF.findall(arg)} - set(values))
                raise CacheError(
                    f"{p}: cannot key `include {arg}` for the cache: "
                    f"{', '.join(missing)} is neither passed (variables) nor an index variable "
                    f"of the deck; pass it, or run without cache")
            todo.append(pathlib.Path(inc))
    return out


def binary_id(cmd):
    """Size and modification time of the lmp executable of `cmd` and of the
    liblammps next to it: a rebuilt binary is another run."""
    exe = next((c for c in cmd if os.path.basename(c).startswith("lmp")), None)
    path = shutil.which(exe) if exe else None
    out = {}
    if path:
        path = pathlib.Path(path).resolve()
        for f in [path] + sorted(path.parent.glob("liblammps*.so*")):
            try:
                st = f.stat()
                out[f.name] = [st.st_size, st.st_mtime_ns]
            except OSError:
                pass
    return out


def cache_key(cmd, files, env=None):
    """The key of a run: its command, the deck files' hashes, the binary
    (binary_id) and the environment variables the caller set for it."""
    extra = dict(binary=binary_id(cmd), env={k: str(v) for k, v in sorted((env or {}).items())})
    return hashlib.sha256(json.dumps(dict(cmd=cmd, files=files, **extra), sort_keys=True)
                          .encode()).hexdigest()


def write_json_atomic(path, data):
    """JSON to path through a temporary file renamed into place."""
    path = pathlib.Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    with open(tmp, "w") as f:
        json.dump(data, f, indent=2, sort_keys=True)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def cached(cwd, key=None):
    """The Run stored in cwd/launch.json (with key `key`, if given), or None."""
    cwd = pathlib.Path(cwd)
    try:
        rec = json.loads((cwd / CACHE).read_text())
        if rec.get("format") != FORMAT or (key is not None and rec.get("key") != key):
            return None
        out = (cwd / "launch.stdout").read_text()
        err = (cwd / "launch.stderr").read_text()
    except (OSError, ValueError):
        return None
    return Run(cmd=rec["cmd"], cwd=str(cwd), rc=rec["rc"], stdout=out, stderr=err,
               wall=rec["wall"], cpu=rec.get("cpu"), started=rec.get("started", ""),
               load1=rec.get("load1"), timed_out=rec.get("timed_out", False), cached=True,
               key=rec["key"], files=rec.get("files", {}))


def lookup(deck, cwd=".", variables=None, files=(), **kw):
    """The cached Run of the run that :func:`run` with these arguments (and
    the same command-line keywords `kw`: np, lmp, log, screen, echo, args,
    mpi_args) would do, or None: run nothing."""
    cwd = pathlib.Path(cwd)
    env = kw.pop("env", None)
    cmd = command(deck, variables, **kw)
    old = cached(cwd, cache_key(cmd, deck_files(deck, cwd, variables, files), env))
    # the records run() would redo are not results
    if old is None or old.timed_out or old.rc in INTERRUPTED:
        return None
    return old


@contextlib.contextmanager
def dir_lock(path):
    """Hold the lock of directory `path` (created if missing): an exclusive
    flock on path/.sph_slip.lock, released on exit (and by the kernel when
    the process dies). A second process asking for it meanwhile gets
    BusyError at once, naming the holder's pid and host. The lock file is
    left in place (removing it would race with a newcomer)."""
    path = pathlib.Path(path)
    path.mkdir(parents=True, exist_ok=True)
    f = open(path / LOCK, "a+")
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        f.seek(0)
        holder = f.read().strip() or "a process"
        f.close()
        raise BusyError(f"{path}: {holder} is running in this directory (it holds "
                        f"{path / LOCK}); wait for it to end or use another directory") from None
    except BaseException:
        f.close()
        raise
    try:
        f.truncate(0)
        f.write(f"pid {os.getpid()} on {platform.node()}\n")
        f.flush()
        yield
    finally:
        f.truncate(0)
        fcntl.flock(f, fcntl.LOCK_UN)
        f.close()


def _signal_group(proc, sig):
    try:
        os.killpg(proc.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def _kill_group(proc, grace=10.0):
    """Stop a run started in its own session: SIGTERM to its process group
    (mpirun passes it on to the ranks, which Open MPI starts in process
    groups of their own, and to what they started), then SIGKILL after
    `grace` seconds."""
    _signal_group(proc, signal.SIGTERM)
    try:
        proc.wait(grace)
    except subprocess.TimeoutExpired:
        pass
    _signal_group(proc, signal.SIGKILL)


def run(deck, cwd=".", variables=None, np=1, timeout=None, lmp=None, log="log.lammps",
        screen=None, echo=None, args=(), mpi_args=(), env=None, cache=False,
        cache_failures=False, force=False, files=(), check=False):
    """Run `deck` with lmp in `cwd` (created if missing); returns a
    :class:`Run`. See the module docstring for np, timeout, env and the
    cache; check=True raises LaunchError when rc != 0."""
    cwd = pathlib.Path(cwd)
    with dir_lock(cwd):
        res = _run_locked(deck, cwd, variables, np, timeout, lmp, log, screen, echo, args,
                          mpi_args, env, cache, cache_failures, force, files)
    return res.check() if check else res


def _run_locked(deck, cwd, variables, np, timeout, lmp, log, screen, echo, args, mpi_args,
                env, cache, cache_failures, force, files):
    """run() with the directory's lock held."""
    variables = dict(variables or {})
    cmd = command(deck, variables, lmp, np, log, screen, echo, args, mpi_args)
    key, hashes = "", {}
    if cache:
        hashes = deck_files(deck, cwd, variables, files)
        key = cache_key(cmd, hashes, env if env is not None and env is not os.environ else None)
        old = None if force else cached(cwd, key)
        if old is not None and not old.timed_out and old.rc not in INTERRUPTED \
                and (old.rc == 0 or cache_failures):
            return old
    # any run in this directory makes an older record stale, cached or not
    (cwd / CACHE).unlink(missing_ok=True)
    started = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    load1 = os.getloadavg()[0]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.time()
    proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, errors="replace", env=clean_env(env),
                            start_new_session=True)
    timed_out = False
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        _kill_group(proc)
        try:                     # ranks in other process groups may hold the pipes
            out, err = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, err = "", ""
        timed_out = True
        out = (out or "") + f"\nTIMEOUT after {timeout:g} s\n"
    except BaseException:               # KeyboardInterrupt: no orphaned ranks
        _kill_group(proc)
        proc.wait()
        raise
    wall = time.time() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    rc = TIMEOUT_RC if timed_out else proc.returncode
    res = Run(cmd=cmd, cwd=str(cwd), rc=rc, stdout=out or "", stderr=err or "", wall=wall,
              cpu=cpu, started=started, load1=load1, timed_out=timed_out, key=key, files=hashes)
    if cache:
        (cwd / "launch.stdout").write_text(res.stdout)
        (cwd / "launch.stderr").write_text(res.stderr)
        rec = dict(format=FORMAT, key=key, cmd=cmd, variables={k: fmt(v) for k, v in
                                                               variables.items()},
                   np=int(np), files=hashes, rc=rc, wall=wall, cpu=cpu, started=started,
                   load1=load1, timed_out=timed_out)
        write_json_atomic(cwd / CACHE, rec)
    return res


def instance(log=None, screen=None, args=(), comm=None):
    """An in-process LAMMPS (the Python module): -log LOG (default none)
    -screen SCREEN (default none) -nocite ARGS."""
    from lammps import lammps
    cmdargs = ["-log", str(log) if log else "none", "-screen", str(screen) if screen else "none",
               "-nocite", *map(str, args)]
    return lammps(cmdargs=cmdargs) if comm is None else lammps(cmdargs=cmdargs, comm=comm)
