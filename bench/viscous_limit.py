#!/usr/bin/python3
"""Two measurements behind the default viscous time-step coefficient of fix
sph/tvf (doc/integration.rst, "The default step").

    source build/env.sh
    /usr/bin/python3 bench/viscous_limit.py channel [--nw 2 4 6 8 12 20]
    /usr/bin/python3 bench/viscous_limit.py pressed [--force 20 40]
                     [--dtvisc 0.125 0.25 0.325 0.4] [--tend 8] [--csound 0]
    (channel: about a minute on one core; pressed: about 20 s per run at the
    scene's sound speed)

channel: the largest stable dt/viscous of a quiescent no-slip channel
(bench/in.viscous_channel) for each number of fluid layers across, by
bisection between 0.05 and 1.6 to 1% (stable: the kinetic energy decays over
1000 steps and lmp ends normally).

pressed: the ellipse of test_ellipse.py's wall-interaction test (beta 1.1,
free slip above, b/dx 5, Re 1, theta0 30 deg) pressed onto the lower wall by
an external force, for each force and dt/viscous, with the scene's own sound
speed (csound 0) or the given one; dt/acoustic 0.5 up to dt/viscous 0.25
(METHOD.md's 0.25 with 0.125), 1.0 above, so that the viscous limit binds;
the health check every 50 steps. Prints whether the run reached tend, the
smallest body-wall gap and the density warnings.

Runs go to bench/results/viscous_limit/ (git-ignored).
"""
import argparse
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))
from sph_slip import launch  # noqa: E402

OUT = ROOT / "bench" / "results" / "viscous_limit"


def channel_stable(nw, dtvisc, nsteps=1000):
    wd = OUT / "channel" / f"nw{nw}" / f"v{dtvisc:.4f}"
    r = launch.run(ROOT / "bench" / "in.viscous_channel", wd,
                   {"nw": nw, "dtvisc": f"{dtvisc:.4f}", "nsteps": nsteps,
                    "common": ROOT / "examples" / "common" / "channel.lmp"})
    m = re.search(r"RESULT .* ratio=(\S+)", r.stdout)
    if r.rc != 0 or not m:
        return False
    ratio = float(m.group(1))
    return ratio == ratio and ratio < 1.0


def channel(args):
    print("fluid layers   largest stable dt/viscous (bracket)")
    for nw in args.nw:
        if nw % 2:
            print(f"{nw:12d}   odd: the scene puts fluid atoms on its wall planes; skipped")
            continue
        lo, hi = 0.05, 1.6
        if not channel_stable(nw, lo):
            print(f"{nw:12d}   unstable at {lo}")
            continue
        while hi - lo > 0.01 * lo:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if channel_stable(nw, mid) else (lo, mid)
        print(f"{nw:12d}   {lo:.3f} ({lo:.4f}, {hi:.4f})", flush=True)


def pressed(args):
    print("force  dt/viscous  dt/acoustic  end t  min gap   density warnings   stop")
    for force in args.force:
        for v in args.dtvisc:
            dtac = 0.5 if v <= 0.25 else 1.0
            if abs(v - 0.125) < 1e-12:
                dtac = 0.25
            wd = OUT / "pressed" / f"c{args.csound:g}_f{force:g}_v{v:g}"
            var = {"common": ROOT / "examples" / "common" / "ellipse_channel.lmp",
                   "beta": 1.1, "Lup": 100, "Y0": 0.0, "theta0": 30.0, "tend": args.tend,
                   "traj": "traj.dat", "dtac": dtac, "dtvisc": v,
                   "body_opts": f"force 0 -{force:g}", "check": "50 0.03 warn"}
            if args.csound > 0:
                var["csound"] = args.csound
            r = launch.run(ROOT / "examples" / "ellipse" / "in.ellipse", wd, var)
            rows = [l.split() for l in (wd / "traj.dat").read_text().splitlines()
                    if l.strip() and not l.startswith("#")] if (wd / "traj.dat").exists() else []
            tlast = float(rows[-1][0]) if rows else float("nan")
            gap = min(float(x[7]) for x in rows) if rows else float("nan")
            warns = re.findall(r"deviates ([0-9.]+)%", r.stdout)
            err = re.search(r"ERROR[^\n]*", r.stdout + r.stderr)
            print(f"{force:5g}  {v:10g}  {dtac:11g}  {tlast:5.3f}  {gap:.4f}   "
                  f"{', '.join(w + '%' for w in warns) or '-':17s}  {err.group(0)[:70] if err else '-'}",
                  flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="what", required=True)
    c = sub.add_parser("channel")
    c.add_argument("--nw", type=int, nargs="+", default=[2, 4, 6, 8, 12, 20])
    p = sub.add_parser("pressed")
    p.add_argument("--force", type=float, nargs="+", default=[20, 40])
    p.add_argument("--dtvisc", type=float, nargs="+", default=[0.125, 0.25, 0.325, 0.4])
    p.add_argument("--tend", type=float, default=8.0)
    p.add_argument("--csound", type=float, default=0.0)
    args = ap.parse_args()
    channel(args) if args.what == "channel" else pressed(args)


if __name__ == "__main__":
    main()
