"""Parameter sweeps over the flagship deck: a TOML config -> cases -> runs.

Config (TOML, read with the standard library's tomllib)::

    [sweep]
    outdir = "runs"          # relative to the config file's directory
    jobs = 2                 # parallel processes (the command line's --jobs wins)
    steady = { window = 10.0, tol = 0.01 }   # optional: stop each case at steady
                             # state (runner.steady_state), tend stays the limit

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
"""
import concurrent.futures as cf
import itertools
import multiprocessing as mp
import pathlib
import sys
import tomllib

from . import levels, runner


def _as_list(v):
    return list(v) if isinstance(v, list) else [v]


def expand_block(block):
    """Cases (list of dicts) of one block: product of lists, zip tables zipped."""
    block = dict(block)
    zips = block.pop("zip", [])
    zips = [zips] if isinstance(zips, dict) else list(zips)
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
    """All cases of a config dict, deduplicated, in a stable order."""
    unknown = set(config) - {"sweep", "defaults", "grid"}
    if unknown:
        raise ValueError(f"unknown config sections: {sorted(unknown)}")
    defaults = config.get("defaults", {})
    blocks = config.get("grid") or [{}]
    if isinstance(blocks, dict):
        blocks = [blocks]
    seen, cases = set(), []
    for b in blocks:
        merged = dict(defaults)
        merged.update(b)
        if "zip" in defaults and "zip" in b:
            dz = defaults["zip"]
            bz = b["zip"]
            merged["zip"] = ([dz] if isinstance(dz, dict) else dz) + ([bz] if isinstance(bz, dict) else bz)
        for c in expand_block(merged):
            c = levels.resolve(c)    # level / accuracy -> res, dtfrac
            key = runner.case_id(c)
            if key not in seen:
                seen.add(key)
                cases.append(c)
    return cases


def load_config(path):
    with open(path, "rb") as f:
        return tomllib.load(f)


def parse_chunk(chunk):
    """'i/n' (0 <= i < n) -> (i, n)."""
    i, n = (int(x) for x in chunk.split("/"))
    if not 0 <= i < n:
        raise ValueError(f"chunk {chunk}: need 0 <= i < n")
    return i, n


def select_chunk(cases, chunk):
    """Round-robin share i of n of the cases (for cluster job arrays)."""
    if chunk is None:
        return cases
    i, n = parse_chunk(chunk) if isinstance(chunk, str) else chunk
    return cases[i::n]


def _worker_init():
    runner.scrub_mpi_env()


def _run_one(job):
    params, casedir, steady = job
    try:
        res = runner.run_case(params, casedir, steady=steady)
        return casedir, "done", res.get("wall_time")
    except Exception as e:  # noqa: BLE001
        return casedir, f"failed: {e!r}", None


def run_sweep(config_path, outdir=None, jobs=None, chunk=None, progress=True):
    """Run (or resume) the sweep; returns dict with lists done, skipped, failed."""
    config_path = pathlib.Path(config_path).resolve()
    cfg = load_config(config_path)
    sw = cfg.get("sweep", {})
    out = pathlib.Path(outdir) if outdir else config_path.parent / sw.get("outdir", "runs")
    out = out.resolve()
    jobs = int(jobs or sw.get("jobs", 1))
    cases = select_chunk(expand(cfg), chunk)
    steady = sw.get("steady")
    if steady is not None and not {"window", "tol"} <= set(steady):
        raise ValueError("[sweep] steady needs window and tol")
    todo, skipped = [], []
    for c in cases:
        d = out / runner.case_id(c)
        (skipped if runner.is_done(d) else todo).append((c, str(d), steady))
    report = dict(outdir=str(out), total=len(cases), skipped=[d for _, d, _ in skipped], done=[],
                  failed=[])
    if not todo:
        return report
    out.mkdir(parents=True, exist_ok=True)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(cases), initial=len(skipped), unit="case", file=sys.stderr)
    # spawn: fresh interpreters (no inherited MPI state); one case per child
    # process, so every case starts clean; a worker that dies (segfault, MPI
    # abort) breaks the pool: its case and those not yet finished are
    # reported failed and the next sweep retries them
    ctx = mp.get_context("spawn")
    with cf.ProcessPoolExecutor(max_workers=min(jobs, len(todo)), mp_context=ctx,
                                initializer=_worker_init, max_tasks_per_child=1) as pool:
        futs = {pool.submit(_run_one, job): job[1] for job in todo}
        for fut in cf.as_completed(futs):
            try:
                casedir, status, wall = fut.result()
            except Exception as e:  # noqa: BLE001 - e.g. BrokenProcessPool
                casedir, status = futs[fut], f"failed: {e!r}"
            if status == "done":
                report["done"].append(casedir)
            else:
                report["failed"].append((casedir, status))
            if bar is not None:
                bar.update(1)
                bar.set_postfix_str(f"{pathlib.Path(casedir).name[:40]} {status[:20]}")
    if bar is not None:
        bar.close()
    return report


def collect(outdir):
    """All result.json of a sweep directory, as a list of dicts."""
    import json
    return [json.loads(p.read_text()) for p in sorted(pathlib.Path(outdir).glob("*/" + runner.RESULT))]
