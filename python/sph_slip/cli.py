"""Command line: python3 -m sph_slip {run,sweep,list,classify,table,plot,analyze,levels} ...

(python/sph-slip runs it with SPH_SLIP_PYTHON, default /usr/bin/python3.)
A case or a sweep that cannot be run (bad parameters, config or options)
ends with one line "ERROR: <command>: <reason>" on stderr and status 2."""
import argparse
import json
import math
import sys

from . import levels


def _value(s):
    """A -p value: int, float or string."""
    for conv in (int, float):
        try:
            return conv(s)
        except ValueError:
            pass
    return s


def _error(cmd, why):
    """One line on stderr; status 2, as for argparse's usage errors."""
    print(f"ERROR: {cmd}: {why}", file=sys.stderr)
    return 2


def _params(pairs):
    out = {}
    for p in pairs or []:
        if "=" not in p:
            raise ValueError(f"-p expects key=value, got {p!r}")
        k, v = p.split("=", 1)
        out[k] = _value(v)
    return out


def _summary(res):
    """One line for people: where the run stopped, the motion and its
    numbers (classifier over the tail), and the health check."""
    from .runner import health_summary
    c = res["classification"]
    t0, t1 = c["t_window"]
    stop = {"steady": f"steady at t = {res['time']:.4g}",
            "time_limit": f"time limit t = {res['time']:.4g} (not shown steady)"}.get(res["stop"], res["stop"])
    period = "none" if c["period"] is None else f"{c['period']:.4g}"
    if c["motion"] in ("tumbling", "rolling"):   # theta runs on: its mean says nothing
        angle = f"{c['turns']:.1f} half turns"
    else:
        angle = (f"theta = {math.degrees(c['theta_mean']):.1f} deg "
                 f"+- {math.degrees(c['theta_amplitude']):.1f}")
    return (f"ellipse: {stop}: {c['motion']}, period {period}, Y/d = {c['y_eq']:.4f} "
            f"+- {c['y_amplitude']:.4f}, {angle}, Omega = {c['omega_mean']:.4g} "
            f"(t = {t0:.4g} to {t1:.4g}); health: {health_summary(res.get('health'), rms=True)}; "
            f"{res['steps']} steps in {res['wall_time']:.0f} s")


# the parameters every table shows; the others a sweep sets (slip_opts,
# dtfrac, ...) follow in the order they first appear
TABLE_KEYS = ("beta", "Re", "Lup", "Llo", "Le", "X0", "Y0", "theta0", "res", "tend")


def table_keys(results):
    """The parameter columns of `table` for these results: TABLE_KEYS, then
    every other parameter a case set, so that cases differing only in it
    are told apart."""
    keys = list(TABLE_KEYS)
    for res in results:
        keys += [k for k in res.get("params", {}) if k not in keys]
    return keys


# the CSV columns of `table --csv` after the parameters: from result.json
# (stop, t_end, cpu_hours), from its classification, then the health summary
# and the fluid's rms density deviation (percent) at its largest density finding
CSV_RESULT = ("stop", "t_end", "motion", "period", "y_eq", "y_amplitude", "theta_mean_deg",
              "theta_amplitude_deg", "turns", "min_gap", "contact_fraction", "health",
              "density_rms_pct", "density_where", "density_body_dx", "density_wall_dx", "cpu_hours")


def _reclassified(res):
    """res with its classification computed again from the case's traj.dat
    (classify_traj with the thresholds the stored one records, those the
    classifier still has; the others at their current defaults)."""
    import pathlib
    from .classify import DEFAULTS, classify_traj
    traj = pathlib.Path(res.get("casedir", "")) / "traj.dat"
    if not traj.exists():
        return res
    old = (res.get("classification") or {}).get("thresholds") or {}
    kw = {k: v for k, v in old.items() if k in DEFAULTS}
    try:
        c = classify_traj(traj, **kw).to_dict()
    except (ValueError, KeyError, IndexError) as e:   # too short, or too few columns
        print(f"table --reclassify: {traj}: {e!r}; the stored call is kept", file=sys.stderr)
        return res
    return dict(res, classification=c)


def _located_worst_density(res):
    """The largest density finding of a result, located (runner.locate_findings;
    results written before the runner located them are located here from the
    case directory), or {}."""
    from .runner import locate_findings, worst_findings
    worst = worst_findings(res.get("health")).get("density")
    if not worst:
        return {}
    if "where" not in worst and res.get("casedir") and res.get("steps"):
        worst = dict(worst)
        locate_findings([worst], res["casedir"], res["time"] / res["steps"])
    return worst


def _table_csv(path, results, keys, health_summary):
    """Write one CSV row per case of a sweep: its parameters (res is the
    level, b/dx), then CSV_RESULT. Angles in degrees; cpu_hours is the wall
    time times the ranks."""
    import csv
    from .runner import density_rms
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(list(keys) + list(CSV_RESULT))
        for res in results:
            p, c = res["params"], res["classification"] or {}

            def num(k, scale=1.0):
                v = c.get(k)
                return "" if v is None else f"{v * scale:.6g}"
            health = health_summary(res["health"]) if "health" in res else ""
            rms = density_rms(res.get("health"))
            worst = _located_worst_density(res)
            w.writerow([p.get(k, "") for k in keys] + [
                res.get("stop", ""), f"{res.get('time', math.nan):.6g}", c.get("motion", ""),
                num("period"), num("y_eq"), num("y_amplitude"), num("theta_mean", 180 / math.pi),
                num("theta_amplitude", 180 / math.pi), num("turns"), num("min_gap"),
                num("contact_fraction"), health, "" if rms is None else f"{rms:.3g}",
                worst.get("where", ""), *(f"{worst[k]:.3g}" if k in worst else ""
                                          for k in ("body_dx", "wall_dx")),
                f"{res['wall_time'] * res.get('nprocs', 1) / 3600:.4f}"])


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m sph_slip",
                                 description="SPH_SLIP study tooling (flagship ellipse deck)")
    sub = ap.add_subparsers(dest="cmd", required=True)

    r = sub.add_parser("run", help="run one case in-process (under mpirun: on all ranks)")
    r.add_argument("-p", "--param", action="append", metavar="KEY=VALUE",
                   help="deck variable, e.g. -p beta=1.4 -p Lup=0.5 (repeatable)")
    r.add_argument("-o", "--outdir", default=".", help="case directory (default: .)")
    r.add_argument("--mpi", action="store_true", help="use the mpi4py world communicator")
    r.add_argument("--steady", nargs=2, type=float, metavar=("WINDOW", "TOL"),
                   help="stop at steady state: the body statistics over the last two windows "
                        "of WINDOW time units agree within TOL (tend stays the time limit)")
    r.add_argument("--level", choices=("coarse", "standard", "paper"),
                   help="accuracy level: picks res and dtfrac (python3 -m sph_slip levels)")
    r.add_argument("--accuracy", type=float, metavar="ERR",
                   help="target error (e.g. 0.01): the cheapest level measured to reach it")
    r.add_argument("--wall-limit", type=float, metavar="SECONDS",
                   help="end the run cleanly after this much wall time (LAMMPS timer "
                        "timeout, whole seconds); result.json records stop time_limit_wall")

    s = sub.add_parser("sweep", help="run or resume a sweep described by a TOML config")
    s.add_argument("config")
    s.add_argument("-j", "--jobs", type=int, help="parallel processes (default: [sweep] jobs or 1)")
    s.add_argument("-o", "--outdir", help="sweep directory (default: [sweep] outdir)")
    s.add_argument("--chunk", metavar="I/N", help="run only share I of N (0 <= I < N), round robin")
    s.add_argument("--timeout", type=float, metavar="SECONDS",
                   help="stop a case that runs longer and record it failed "
                        "(default: [sweep] timeout or none)")
    s.add_argument("--wall-limit", type=float, metavar="SECONDS",
                   help="end each case cleanly after this much wall time and record its "
                        "result with stop time_limit_wall (default: [sweep] wall_limit or none)")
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
    t.add_argument("--csv", metavar="FILE", help="also write every case to FILE as CSV: parameters, "
                   "start, level (b/dx), stop, motion, period, Y/d, mean angle, smallest gap, health, "
                   "CPU hours")
    t.add_argument("--reclassify", action="store_true", help="classify each case again from its "
                   "traj.dat with the current classifier (and the thresholds its result.json records), "
                   "not the call stored when it ran")

    pl = sub.add_parser("plot", help="write a PNG figure of a dump, runs or a sweep")
    pl.add_argument("kind", choices=("profile", "pressure", "surface", "trajectory", "period",
                                     "phase", "equilibrium"))
    pl.add_argument("inputs", nargs="+", help="profile/pressure/surface: a dump; trajectory: "
                    "traj.dat files or case directories; period: case directories (one period "
                    "of each); phase: sweep directories (a panel each); equilibrium: a sweep directory")
    pl.add_argument("-o", "--out", required=True, help="PNG file to write")
    pl.add_argument("--scene", help="scene.json (default: next to the dump)")
    pl.add_argument("--reclassify", action="store_true",
                    help="phase/equilibrium: classify each case again from its traj.dat with the "
                         "current classifier (as table --reclassify)")
    pl.add_argument("--frame", type=int, default=-1, help="dump frame (default: the last)")
    pl.add_argument("--nbins", type=int, help="profile: y-bins (default 2d/dx)")
    pl.add_argument("--exclude", type=float, help="profile: leave out |x - X_ellipse| < W")
    pl.add_argument("--nx", type=int, default=200, help="pressure: grid cells along x")
    pl.add_argument("--ny", type=int, help="pressure: grid cells along y (default: square)")
    pl.add_argument("--average", type=int, default=1, metavar="N",
                    help="pressure/surface: the mean of the N frames up to --frame (the map "
                    "moving with the body's x, the surface at body-fixed angles)")
    pl.add_argument("--ngamma", type=int, default=180, help="surface: number of angles")
    pl.add_argument("--label", default="Lup", help="trajectory: parameter naming each run")
    pl.add_argument("--x", default="Lup", help="phase/equilibrium: parameter on the x axis")
    pl.add_argument("--y", default="beta", help="phase: parameter on the y axis")
    pl.add_argument("--series", help="equilibrium: one line per value of this parameter "
                    "(default: --y)")

    sub.add_parser("levels", help="the accuracy levels: res, dtfrac and measured errors")

    an = sub.add_parser("analyze", help="profile L2 error and surface pressure extremes of a "
                        "dump (prints JSON)")
    an.add_argument("dump")
    an.add_argument("--scene", help="scene.json (default: next to the dump)")
    an.add_argument("--frame", type=int, default=-1, help="dump frame (default: the last)")
    an.add_argument("--nbins", type=int)
    an.add_argument("--exclude", type=float, help="leave out |x - X_ellipse| < W in the profile")
    an.add_argument("--ngamma", type=int, default=180)

    a = ap.parse_args(argv)
    if a.cmd == "run":
        from .runner import check_params, check_wall_limit, run_case
        steady = dict(window=a.steady[0], tol=a.steady[1]) if a.steady else None
        try:
            params = _params(a.param)
            if a.level:
                params["level"] = a.level
            if a.accuracy is not None:
                params["accuracy"] = a.accuracy
            params = levels.resolve(params)    # once: run_case is told so
            check_params(params)
            wall_limit = check_wall_limit(a.wall_limit, "--wall-limit")
        except ValueError as e:
            return _error("run", e)
        res = run_case(params, a.outdir, use_mpi=a.mpi, steady=steady, resolved=True,
                       wall_limit=wall_limit)
        if res.get("classification"):
            print(json.dumps({k: res[k] for k in ("case", "status", "stop", "wall_time")}
                             | {"motion": res["classification"]["motion"]}))
            print(_summary(res))
        elif "classification_error" in res:     # too short a run (tend or --wall-limit)
            print(json.dumps({k: res[k] for k in ("case", "status", "stop", "wall_time")}
                             | {"motion": None}))
            print(f"ellipse: {res['stop']} at t = {res['time']:.4g}, too short to classify: "
                  f"{res['classification_error']}")
        return 0
    if a.cmd == "sweep":
        from .sweep import ConfigError, run_sweep
        try:
            rep = run_sweep(a.config, outdir=a.outdir, jobs=a.jobs, chunk=a.chunk,
                            progress=not a.no_progress, timeout=a.timeout,
                            wall_limit=a.wall_limit)
        except ConfigError as e:
            return _error("sweep", e)
        walled = f"; {len(rep['wall_limited'])} of those run stopped at the wall-time limit" \
            if rep.get("wall_limited") else ""
        print(f"{rep['outdir']}: {rep['total']} cases, {len(rep['done'])} run, "
              f"{len(rep['skipped'])} already done, {len(rep['failed'])} failed{walled}")
        for d, why in rep["failed"]:
            print(f"FAILED {d}: {why}", file=sys.stderr)
        return 1 if rep["failed"] else 0
    if a.cmd == "list":
        from . import runner, sweep
        try:
            plan = sweep.plan(a.config, outdir=a.outdir, chunk=a.chunk)
        except sweep.ConfigError as e:
            return _error("list", e)
        for case in plan["cases"]:
            d = plan["outdir"] / runner.case_id(case)
            print(("done " if runner.is_done(d, runner.case_inputs(case, d)) else "todo ") + json.dumps(case))
        return 0
    if a.cmd == "classify":
        from .classify import classify_traj
        print(json.dumps(classify_traj(a.traj, tail=a.tail).to_dict(), indent=2))
        return 0
    if a.cmd == "table":
        from .sweep import collect
        from .runner import health_summary
        results = collect(a.outdir)
        if a.reclassify:
            results = [_reclassified(res) for res in results]
        keys = table_keys(results)
        print("# " + " ".join(keys) + " motion period y_eq wall_time health")
        for res in results:
            p, c = res["params"], res["classification"]
            if c is None:       # too short to classify (a short tend or the wall-time limit)
                c = dict(motion=res.get("stop", "-"), period="-", y_eq=math.nan)
            # one word per value: a deck string such as "navier traction" joined by _
            vals = [str(p.get(k, "-")).replace(" ", "_") for k in keys]
            # results written before the health check have no "health" entry
            health = health_summary(res["health"]) if "health" in res else "-"
            print(" ".join(vals), c["motion"], c["period"], f"{c['y_eq']:.4f}",
                  f"{res['wall_time']:.1f}", health)
        if a.csv:
            _table_csv(a.csv, results, keys, health_summary)
        return 0
    if a.cmd == "plot":
        from . import plots
        k, inp = a.kind, a.inputs
        if k in ("profile", "pressure", "surface", "equilibrium") and len(inp) != 1:
            raise SystemExit(f"plot {k} takes one input, got {len(inp)}")
        try:
            out = _plot(plots, k, inp, a)
        except ValueError as e:        # e.g. a scene.json kernel the analysis cannot handle
            return _error("plot", e)
        print(out)
        return 0
    if a.cmd == "levels":
        def pct(v):
            return "-" if v is None else f"{100 * v:.2f}%"
        print("# level res dtfrac jeffery_period_error channel_Yd_error(of d)")
        for name, res, dtfrac, ej, ec, est in levels.table():
            print(name, res, dtfrac, pct(ej), pct(ec), "(estimated)" if est else "")
        return 0
    if a.cmd == "analyze":
        from . import analysis
        try:
            f = analysis.load(a.dump, a.scene)[a.frame]
            out = analysis.summary(f, nbins=a.nbins, exclude=a.exclude, ngamma=a.ngamma)
        except ValueError as e:
            return _error("analyze", e)
        print(json.dumps(out, indent=2))
        return 0
    return 2


def _plot(plots, k, inp, a):
    """The figure of `plot`; returns its path."""
    if k == "profile":
        out = plots.profile_figure(inp[0], a.scene, a.out, frame=a.frame, nbins=a.nbins,
                                   exclude=a.exclude)
    elif k == "pressure":
        out = plots.pressure_map_figure(inp[0], a.scene, a.out, frame=a.frame, average=a.average,
                                        nx=a.nx,
                                        ny=a.ny)
    elif k == "surface":
        out = plots.surface_pressure_figure(inp[0], a.scene, a.out, frame=a.frame, average=a.average,
                                            ngamma=a.ngamma)
    elif k == "trajectory":
        out = plots.trajectory_figure(inp, a.out, label=a.label)
    elif k == "period":
        out = plots.period_figure(inp, a.out)
    elif k == "phase":
        out = plots.phase_diagram_figure(inp, x=a.x, y=a.y, out=a.out,
                                         transform=_reclassified if a.reclassify else None)
    else:
        out = plots.equilibrium_figure(inp[0], x=a.x, out=a.out, series=a.series or a.y,
                                       transform=_reclassified if a.reclassify else None)
    return out


if __name__ == "__main__":
    sys.exit(main())


def entry():
    """The command (python3 -m sph_slip and the installed sph-slip): main(),
    and no traceback when the reader of the output goes away (e.g. `list cfg
    | head`); stdout then goes to /dev/null so that the final flush does not
    raise again."""
    import os
    try:
        sys.exit(main())
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(1)
