"""Parameter sweeps over the flagship deck: a TOML config -> cases -> runs.

Config (TOML, read with the standard library's tomllib)::

    [sweep]
    outdir = "runs"          # relative to the config file's directory
    jobs = 2                 # parallel processes (the command line's --jobs wins)
    steady = { window = 10.0, tol = 0.01 }   # optional: stop each case at steady
                             # state (runner.steady_state), tend stays the limit
    timeout = 3600           # optional: stop a case after this many seconds and
                             # record it failed (the command line's --timeout wins)
    wall_limit = 1800        # optional: end each case cleanly after this much wall
                             # time (LAMMPS timer timeout, whole seconds); its
                             # result.json has stop = "time_limit_wall" and counts
                             # as done (the command line's --wall-limit wins)

    [defaults]               # shared by every block (scalars or lists)
    res = 5
    tend = 20.0

    [[grid]]                 # one block: product over its list-valued keys
    beta = [1.4, 2.0]
    Lup = [0.1, 0.5, 1.0]
    Llo = 0.0

    [[grid]]                 # another block (union of blocks)
    beta = 1.4
    zip = { Lup = [0.1, 0.2], Llo = [0.1, 0.2] }   # zipped, not crossed

A case may give ``level = "coarse" | "standard" | "paper"`` or a target
error ``accuracy = 0.01`` instead of res: sph_slip.levels picks res and
dtfrac from the accuracy-cost chart.

``zip`` may be one table or an array of tables; the lists inside one table
have equal lengths and vary together (e.g. L_up = L_lo, or (X0, Y0, theta0)
starts). Without [[grid]] the [defaults] alone form one block. Identical
cases are run once. Each case runs in directory outdir/<case_id>.

Before anything runs, the whole config is checked: TOML syntax, the keys of
[sweep], the layout of the blocks, zip lengths, level / accuracy, and the
parameter names against the variables of the deck (runner.check_params);
a fault raises ConfigError (a ValueError), which the command line prints as
one line with exit status 2.
"""
import itertools
import multiprocessing as mp
import multiprocessing.connection
import pathlib
import re
import signal
import sys
import time
import tomllib

from . import levels, runner


class ConfigError(ValueError):
    """A sweep config, or a sweep option, that cannot be run: the command
    line prints its message as one line and exits with status 2."""


# the keys of [sweep] and of its steady table
SWEEP_KEYS = ("outdir", "jobs", "steady", "timeout", "wall_limit")
STEADY_KEYS = ("window", "tol", "check")


def _as_list(v):
    return list(v) if isinstance(v, list) else [v]


def _tables(v, what):
    """A table or an array of tables as a list of dicts."""
    if isinstance(v, dict):
        return [v]
    if isinstance(v, list) and all(isinstance(x, dict) for x in v):
        return list(v)
    raise ValueError(f"{what} must be a table or an array of tables, got {v!r}")


def expand_block(block):
    """Cases (list of dicts) of one block: product of lists, zip tables zipped."""
    block = dict(block)
    zips = _tables(block.pop("zip", []), "zip")
    axes = []   # each axis: list of partial dicts
    for k, v in block.items():
        axes.append([{k: x} for x in _as_list(v)])
    for z in zips:
        lens = {k: len(_as_list(v)) for k, v in z.items()}
        if len(set(lens.values())) > 1:
            raise ValueError(f"zip lists of unequal lengths: {lens}")
        n = next(iter(lens.values()), 0)
        axes.append([{k: _as_list(v)[i] for k, v in z.items()} for i in range(n)])
    cases = []
    for combo in itertools.product(*axes):
        c = {}
        for part in combo:
            c.update(part)
        cases.append(c)
    return cases


def expand(config):
    """All cases of a config dict, deduplicated, in a stable order; level /
    accuracy resolved to res and dtfrac here, once (the runner is told so)."""
    unknown = set(config) - {"sweep", "defaults", "grid"}
    if unknown:
        raise ValueError(f"unknown config sections: {sorted(unknown)} (known: sweep, defaults, grid)")
    defaults = config.get("defaults", {})
    if not isinstance(defaults, dict):
        raise ValueError(f"defaults must be a table, got {defaults!r}")
    blocks = _tables(config.get("grid") or [{}], "grid")
    seen, cases = set(), []
    for b in blocks:
        merged = dict(defaults)
        merged.update(b)
        if "zip" in defaults and "zip" in b:
            merged["zip"] = _tables(defaults["zip"], "zip") + _tables(b["zip"], "zip")
        for c in expand_block(merged):
            c = levels.resolve(c)    # level / accuracy -> res, dtfrac
            key = runner.case_id(c)
            if key not in seen:
                seen.add(key)
                cases.append(c)
    return cases


def _number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def settings(config):
    """The checked [sweep] table: dict(outdir, jobs, steady, timeout, wall_limit) with
    None for what it does not give. Unknown keys are errors (ValueError)."""
    sw = config.get("sweep", {})
    if not isinstance(sw, dict):
        raise ValueError(f"[sweep] must be a table, got {sw!r}")
    unknown = sorted(set(sw) - set(SWEEP_KEYS))
    if unknown:
        raise ValueError(f"unknown [sweep] key{'s' if len(unknown) > 1 else ''} "
                         f"{', '.join(map(repr, unknown))}: known are {', '.join(SWEEP_KEYS)}")
    out = dict(outdir=sw.get("outdir"), jobs=sw.get("jobs"), steady=sw.get("steady"),
               timeout=sw.get("timeout"), wall_limit=sw.get("wall_limit"))
    runner.check_wall_limit(out["wall_limit"], "[sweep] wall_limit")
    if out["outdir"] is not None and not isinstance(out["outdir"], str):
        raise ValueError(f"[sweep] outdir must be a string, got {out['outdir']!r}")
    if out["jobs"] is not None and not (isinstance(out["jobs"], int) and not
                                        isinstance(out["jobs"], bool) and out["jobs"] >= 1):
        raise ValueError(f"[sweep] jobs must be a positive integer, got {out['jobs']!r}")
    if out["timeout"] is not None and not (_number(out["timeout"]) and out["timeout"] > 0):
        raise ValueError(f"[sweep] timeout must be a positive number of seconds, "
                         f"got {out['timeout']!r}")
    st = out["steady"]
    if st is not None:
        if not isinstance(st, dict) or not {"window", "tol"} <= set(st):
            raise ValueError(f"[sweep] steady needs window and tol (check optional), got {st!r}")
        bad = sorted(set(st) - set(STEADY_KEYS))
        if bad:
            raise ValueError(f"unknown [sweep] steady key(s) {', '.join(map(repr, bad))}: "
                             f"known are {', '.join(STEADY_KEYS)}")
        if not all(_number(v) and v > 0 for v in st.values()):
            raise ValueError(f"[sweep] steady values must be positive numbers, got {st!r}")
    return out


def load_config(path):
    """The config dict of a TOML file, with [sweep] and the layout of the
    blocks checked; ConfigError (a ValueError) names the file and the fault."""
    try:
        with open(path, "rb") as f:
            cfg = tomllib.load(f)
    except OSError as e:
        raise ConfigError(f"{path}: cannot read the config: {e.strerror or e}") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: invalid TOML: {e}") from None
    try:
        settings(cfg)
    except ValueError as e:
        raise ConfigError(f"{path}: {e}") from None
    return cfg


def parse_chunk(chunk):
    """'i/n' (0 <= i < n) -> (i, n); ConfigError otherwise."""
    m = re.fullmatch(r"\s*(\d+)\s*/\s*(\d+)\s*", chunk) if isinstance(chunk, str) else None
    if not m or not int(m.group(1)) < int(m.group(2)):
        raise ConfigError(f"--chunk expects I/N with integers 0 <= I < N, got {chunk!r}")
    return int(m.group(1)), int(m.group(2))


def select_chunk(cases, chunk):
    """Round-robin share i of n of the cases (for cluster job arrays)."""
    if chunk is None:
        return cases
    i, n = parse_chunk(chunk if isinstance(chunk, str) else f"{chunk[0]}/{chunk[1]}")
    return cases[i::n]


def plan(config_path, outdir=None, jobs=None, chunk=None, timeout=None, wall_limit=None):
    """Everything a sweep (or `list`) needs, checked before anything runs:
    dict(outdir, cases (of the chunk), jobs, steady, timeout, wall_limit). Every case of
    the config, not only the chunk's, is checked against the deck's
    variables (runner.check_params). Raises ConfigError."""
    config_path = pathlib.Path(config_path)
    cfg = load_config(config_path)
    sw = settings(cfg)
    try:
        cases = expand(cfg)
        known = runner.deck_variables()
        for c in cases:
            runner.check_params(c, known=known)
    except ValueError as e:
        raise ConfigError(f"{config_path}: {e}") from None
    cases = select_chunk(cases, chunk)
    if jobs is not None and not jobs >= 1:
        raise ConfigError(f"--jobs must be at least 1, got {jobs}")
    if timeout is not None and not timeout > 0:
        raise ConfigError(f"--timeout must be a positive number of seconds, got {timeout:g}")
    try:
        runner.check_wall_limit(wall_limit, "--wall-limit")
    except ValueError as e:
        raise ConfigError(str(e)) from None
    out = pathlib.Path(outdir) if outdir else config_path.resolve().parent / (sw["outdir"] or "runs")
    timeout = timeout if timeout is not None else sw["timeout"]
    wall_limit = runner.check_wall_limit(wall_limit if wall_limit is not None
                                         else sw["wall_limit"])
    if timeout is not None and wall_limit is not None and not timeout > wall_limit:
        raise ConfigError(f"the timeout ({timeout:g} s, a hard stop recorded failed) must exceed "
                          f"the wall-time limit ({wall_limit} s, a clean stop): raise it or drop it")
    return dict(outdir=out.resolve(), cases=cases, jobs=int(jobs or sw["jobs"] or 1),
                steady=sw["steady"], timeout=timeout, wall_limit=wall_limit)


def _child(params, casedir, steady, conn, wall_limit=None):
    """One case in a fresh (spawned) process; reports (status, detail) on conn:
    ("done", stop) or ("failed", error)."""
    runner.scrub_mpi_env()
    try:
        res = runner.run_case(params, casedir, steady=steady, resolved=True,
                              wall_limit=wall_limit)
        conn.send(("done", res.get("stop")))
    except Exception as e:  # noqa: BLE001 - recorded by run_case, reported here
        conn.send(("failed", repr(e)[:4000]))
    conn.close()


def _record_failure(casedir, params, error, wall):
    """failed.json for a case whose process could not write one itself."""
    casedir = pathlib.Path(casedir)
    casedir.mkdir(parents=True, exist_ok=True)
    runner.write_json_atomic(casedir / runner.FAILED,
                             dict(params=dict(params), case=casedir.name, status="failed",
                                  error=error, wall_time=wall))


def _stop(proc):
    """End a case's process: SIGTERM, then SIGKILL after 10 s."""
    proc.terminate()
    proc.join(10)
    if proc.is_alive():
        proc.kill()
        proc.join()


def _finished(proc, conn, casedir, params, started):
    """(status, stop) of a case whose process has ended (stop: result.json's,
    None when the process did not report it)."""
    proc.join()
    msg = None
    try:
        if conn.poll():
            msg = conn.recv()
    except (EOFError, OSError):
        pass
    conn.close()
    if msg is not None:
        return ("done", msg[1]) if msg[0] == "done" else (f"failed: {msg[1]}", None)
    if runner.is_done(casedir):
        return "done", None
    code = proc.exitcode
    why = (f"signal {signal.Signals(-code).name}" if code is not None and code < 0
           and -code in signal.valid_signals() else f"exit code {code}")
    error = f"the case's process died ({why}) without a result"
    _record_failure(casedir, params, error, time.time() - started)
    return f"failed: {error}", None


def run_sweep(config_path, outdir=None, jobs=None, chunk=None, progress=True, timeout=None,
              wall_limit=None):
    """Run (or resume) the sweep; returns dict with lists done, skipped,
    failed and wall_limited (the done cases that the wall-time limit ended:
    result.json with stop "time_limit_wall"; they count as done).

    Each case runs in its own spawned process (fresh interpreter, no
    inherited MPI state), at most `jobs` at a time. A case that fails (an
    exception, a crash of its process, or longer than `timeout` seconds
    from the start of its process, when given: it is then stopped) is
    recorded with its error in failed.json and in `failed`; the other cases
    run on, and the next sweep retries it. Raises ConfigError (before
    running anything) for a config or option that cannot be run."""
    p = plan(config_path, outdir=outdir, jobs=jobs, chunk=chunk, timeout=timeout,
             wall_limit=wall_limit)
    out, cases, jobs, steady, timeout, wall_limit = (
        p[k] for k in ("outdir", "cases", "jobs", "steady", "timeout", "wall_limit"))
    todo, skipped = [], []
    for c in cases:
        d = out / runner.case_id(c)
        (skipped if runner.is_done(d, runner.case_inputs(c, d)) else todo).append((c, str(d)))
    report = dict(outdir=str(out), total=len(cases), skipped=[d for _, d in skipped], done=[],
                  failed=[], wall_limited=[])
    if not todo:
        return report
    out.mkdir(parents=True, exist_ok=True)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(cases), initial=len(skipped), unit="case", file=sys.stderr)
    ctx = mp.get_context("spawn")
    pending, running = list(todo), {}    # running: sentinel -> (proc, conn, case, dir, t0)
    try:
        while pending or running:
            while pending and len(running) < jobs:
                params, d = pending.pop(0)
                rd, wr = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_child, args=(params, d, steady, wr, wall_limit))
                proc.start()
                wr.close()
                running[proc.sentinel] = (proc, rd, params, d, time.time())
            wait = None
            if timeout is not None:
                first = min(t0 for *_, t0 in running.values())
                wait = max(0.0, first + timeout - time.time())
            ready = set(mp.connection.wait(list(running), timeout=wait))
            now = time.time()
            for key in list(running):
                proc, rd, params, d, t0 = running[key]
                if key in ready:
                    status, stop = _finished(proc, rd, d, params, t0)
                    if stop == runner.WALL_STOP:
                        report["wall_limited"].append(d)
                elif timeout is not None and now - t0 >= timeout:
                    _stop(proc)
                    rd.close()
                    if runner.is_done(d):       # finished just as time ran out
                        status = "done"
                    else:
                        error = (f"timeout: the case ran longer than {timeout:g} s "
                                 "and was stopped")
                        _record_failure(d, params, error, time.time() - t0)
                        status = f"failed: {error}"
                else:
                    continue
                del running[key]
                if status == "done":
                    report["done"].append(d)
                else:
                    report["failed"].append((d, status))
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix_str(f"{pathlib.Path(d).name[:40]} {status[:20]}")
    finally:
        for proc, rd, *_ in running.values():    # interrupted: stop what still runs
            _stop(proc)
            rd.close()
        if bar is not None:
            bar.close()
    return report


def collect(outdir):
    """All result.json of a sweep directory, as a list of dicts, each with
    casedir (its directory; not stored in the file)."""
    import json
    out = []
    for p in sorted(pathlib.Path(outdir).glob("*/" + runner.RESULT)):
        res = json.loads(p.read_text())
        res["casedir"] = str(p.parent)
        out.append(res)
    return out
