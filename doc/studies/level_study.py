#!/usr/bin/python3
"""Level convergence of the motion types (issue 15; doc/reproduction.rst).

Runs (or, with --skip-runs, reads) the sweep examples/sweep/level_study.toml,
writes every case to doc/studies/level_study.csv (``python3 -m sph_slip
table --csv``: parameters, level, stop, motion, period, Y/d, angles, gap,
contact, health, CPU hours) and prints, per case and level, the
classifier's motion, period and mean angle next to estimates made here
without the classifier, from the same second half of traj.dat:

* the period: the first maximum of the autocorrelation of sin 2 theta
  (theta and theta + pi are the same orientation), refined by a parabola;
  for a tumbling or rolling body that is the time of a half turn, for an
  oscillating one the period of its swing, as the classifier defines them;
* the mean angle: the mean of theta taken modulo pi without jumps
  (unwrapped 2 theta over 2), folded into (-90, 90] degrees: the
  classifier's definition, computed again here (a plain time mean, where
  the classifier integrates by the trapezoidal rule).

    source build/env.sh
    /usr/bin/python3 doc/studies/level_study.py [--runs DIR] [--skip-runs]
"""
import argparse
import math
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
CONFIG = ROOT / "examples" / "sweep" / "level_study.toml"
CSV = ROOT / "doc" / "studies" / "level_study.csv"


def autocorr_period(t, s):
    """First maximum of the normalised autocorrelation of s(t) (uniform t)
    after its first zero, refined by a parabola through the three samples
    around it; nan if there is none within the window."""
    s = np.asarray(s) - np.mean(s)
    n = len(s)
    if n < 8 or not np.any(s):
        return math.nan
    ac = np.correlate(s, s, mode="full")[n - 1:] / (np.arange(n, 0, -1) * np.var(s))
    ac = ac[: 3 * n // 4 + 1]    # lags with at least a quarter of the window behind them
    zero = np.argmax(ac < 0)
    if zero == 0:
        return math.nan
    # the first local maximum (above 0) after the first zero: the global one
    # can be a later multiple of the period
    peaks = [k for k in range(zero + 1, len(ac) - 1)
             if ac[k] > 0 and ac[k - 1] < ac[k] >= ac[k + 1]]
    if not peaks:
        return math.nan
    k = peaks[0]
    a, b, c = ac[k - 1], ac[k], ac[k + 1]
    shift = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) != 0 else 0.0
    return float((k + shift) * (t[1] - t[0]))


def independent(traj, tail=0.5):
    d = np.loadtxt(traj, comments="#")
    t, y, th = d[:, 0], d[:, 2], d[:, 3]
    keep = t >= t[0] + (1 - tail) * (t[-1] - t[0])
    t, y, th = t[keep], y[keep], th[keep]
    half = np.unwrap(2 * th) / 2
    mean = (np.mean(half) + math.pi / 2) % math.pi - math.pi / 2
    return autocorr_period(t, np.sin(2 * th)), math.degrees(mean), float(np.mean(y))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", default=str(ROOT / "examples" / "sweep" / "runs_level_study"))
    ap.add_argument("--skip-runs", action="store_true")
    a = ap.parse_args()
    if not a.skip_runs:
        subprocess.run([sys.executable, "-m", "sph_slip", "sweep", str(CONFIG), "-o", a.runs], check=True)
    subprocess.run([sys.executable, "-m", "sph_slip", "table", a.runs, "--csv", str(CSV)],
                   check=True, stdout=subprocess.DEVNULL)
    import csv
    import json
    rows = []
    for res in sorted(pathlib.Path(a.runs).glob("*/result.json")):
        r = json.loads(res.read_text())
        c = r.get("classification") or {}
        per, ang, yd = independent(res.parent / "traj.dat")
        p = r["params"]
        case = " ".join(f"{k}={p[k]}" for k in ("beta", "Lup", "Llo", "Le") if k in p)
        rows.append((case, p["res"], c.get("motion"), c.get("period"), per,
                     math.degrees(c.get("theta_mean", math.nan)), ang, c.get("y_eq"), yd))
    print(f"{'case':28s} {'b/dx':>4s} {'motion':9s} {'period':>8s} {'(acf)':>8s} "
          f"{'theta':>8s} {'(mean)':>8s} {'Y/d':>8s} {'(mean)':>8s}")
    for case, lev, mo, per, per2, th, th2, y, y2 in sorted(rows):
        fmt = lambda v: "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.3f}"
        print(f"{case:28s} {lev:>4} {mo:9s} {fmt(per):>8s} {fmt(per2):>8s} {th:8.1f} {th2:8.1f} "
              f"{fmt(y):>8s} {fmt(y2):>8s}")


if __name__ == "__main__":
    main()
