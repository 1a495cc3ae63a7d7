"""Command line: python3 -m sph_slip {run,sweep,list,classify,table} ..."""
import argparse
import json
import pathlib
import sys


def _value(s):
    """A -p value: int, float or string."""
    for conv in (int, float):
        try:
            return conv(s)
        except ValueError:
            pass
    return s


def _params(pairs):
    out = {}
    for p in pairs or []:
        if "=" not in p:
            raise SystemExit(f"-p expects key=value, got {p!r}")
        k, v = p.split("=", 1)
        out[k] = _value(v)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m sph_slip",
                                 description="SPH_SLIP study tooling (flagship ellipse deck)")
    sub = ap.add_subparsers(dest="cmd", required=True)

    r = sub.add_parser("run", help="run one case in-process (under mpirun: on all ranks)")
    r.add_argument("-p", "--param", action="append", metavar="KEY=VALUE",
                   help="deck variable, e.g. -p beta=1.4 -p Lup=0.5 (repeatable)")
    r.add_argument("-o", "--outdir", default=".", help="case directory (default: .)")
    r.add_argument("--mpi", action="store_true", help="use the mpi4py world communicator")

    s = sub.add_parser("sweep", help="run or resume a sweep described by a TOML config")
    s.add_argument("config")
    s.add_argument("-j", "--jobs", type=int, help="parallel processes (default: [sweep] jobs or 1)")
    s.add_argument("-o", "--outdir", help="sweep directory (default: [sweep] outdir)")
    s.add_argument("--chunk", metavar="I/N", help="run only share I of N (0 <= I < N), round robin")
    s.add_argument("--no-progress", action="store_true")

    ls = sub.add_parser("list", help="print the cases of a config (and whether done)")
    ls.add_argument("config")
    ls.add_argument("-o", "--outdir")
    ls.add_argument("--chunk", metavar="I/N")

    c = sub.add_parser("classify", help="classify a traj.dat (prints JSON)")
    c.add_argument("traj")
    c.add_argument("--tail", type=float, default=0.5)

    t = sub.add_parser("table", help="one line per finished case of a sweep directory")
    t.add_argument("outdir")

    a = ap.parse_args(argv)
    if a.cmd == "run":
        from .runner import run_case
        res = run_case(_params(a.param), a.outdir, use_mpi=a.mpi)
        if res.get("classification"):
            print(json.dumps({k: res[k] for k in ("case", "status", "stop", "wall_time")}
                             | {"motion": res["classification"]["motion"]}))
        return 0
    if a.cmd == "sweep":
        from .sweep import run_sweep
        rep = run_sweep(a.config, outdir=a.outdir, jobs=a.jobs, chunk=a.chunk,
                        progress=not a.no_progress)
        print(f"{rep['outdir']}: {rep['total']} cases, {len(rep['done'])} run, "
              f"{len(rep['skipped'])} already done, {len(rep['failed'])} failed")
        for d, why in rep["failed"]:
            print(f"FAILED {d}: {why}", file=sys.stderr)
        return 1 if rep["failed"] else 0
    if a.cmd == "list":
        from . import runner, sweep
        cfg_path = pathlib.Path(a.config).resolve()
        cfg = sweep.load_config(cfg_path)
        out = pathlib.Path(a.outdir) if a.outdir else cfg_path.parent / cfg.get("sweep", {}).get("outdir", "runs")
        for case in sweep.select_chunk(sweep.expand(cfg), a.chunk):
            d = out / runner.case_id(case)
            print(("done " if runner.is_done(d) else "todo ") + json.dumps(case))
        return 0
    if a.cmd == "classify":
        from .classify import classify_traj
        print(json.dumps(classify_traj(a.traj, tail=a.tail).to_dict(), indent=2))
        return 0
    if a.cmd == "table":
        from .sweep import collect
        keys = ("beta", "Re", "Lup", "Llo", "Le", "X0", "Y0", "theta0", "res", "tend")
        print("# " + " ".join(keys) + " motion period y_eq wall_time")
        for res in collect(a.outdir):
            p, c = res["params"], res["classification"]
            vals = [str(p.get(k, "-")) for k in keys]
            print(" ".join(vals), c["motion"], c["period"], f"{c['y_eq']:.4f}",
                  f"{res['wall_time']:.1f}")
        return 0
    return 2


if __name__ == "__main__":
    sys.exit(main())
