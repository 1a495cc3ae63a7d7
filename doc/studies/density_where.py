#!/usr/bin/python3
"""Where the density warnings of the study's runs sit (doc/integration.rst,
"Where the largest deviations sit"): every density finding of every case
directory given (a case directory, or a sweep directory of them), located
by sph_slip.locate (the atom's distance from the body's surface and from
the nearer wall, in spacings, at the finding's step), and counted by class:
gap (within 2 dx of both), body, wall, bulk.

    source build/env.sh
    /usr/bin/python3 doc/studies/density_where.py examples/sweep/runs_scenario1_re10 ... [--list]
"""
import argparse
import json
import pathlib

import numpy as np

from sph_slip import runner

CLASSES = ("gap", "body", "wall", "bulk")


def case_dirs(paths):
    for p in map(pathlib.Path, paths):
        if (p / runner.RESULT).exists():
            yield p
        else:
            yield from sorted(q.parent for q in p.glob("*/" + runner.RESULT))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--list", action="store_true", help="one line per finding")
    a = ap.parse_args()
    rows, ncases, nwarned = [], 0, 0
    for d in case_dirs(a.dirs):
        res = json.loads((d / runner.RESULT).read_text())
        ncases += 1
        # logs before 24 Dec 2026 repeat a run's end-of-run warning after
        # each later 'run N pre no' segment: each finding once
        dens, seen = [], set()
        for f in runner.health_findings(d / "log.lammps"):
            if f["kind"] == "density" and (f["step"], f["value"]) not in seen:
                seen.add((f["step"], f["value"]))
                dens.append(f)
        if not dens or not res.get("steps"):
            continue
        nwarned += 1
        runner.locate_findings(dens, d, res["time"] / res["steps"])
        res_level = res.get("params", {}).get("res", "")
        for f in dens:
            if "where" in f:
                rows.append((d.name, res_level, f["value"], f.get("rms", float("nan")), f["body_dx"],
                             f["wall_dx"], f["where"]))
    if a.list:
        for r in rows:
            print(f"{r[0][:58]:58s} b/dx {r[1]!s:>3}  {r[2]:5.2f}% (rms {r[3]:.2f}%)  body {r[4]:6.2f} dx"
                  f"  wall {r[5]:6.2f} dx  {r[6]}")
    print(f"{ncases} cases, {nwarned} with density findings, {len(rows)} findings located")
    if not rows:
        return
    val = np.array([r[2] for r in rows])
    where = np.array([r[6] for r in rows])
    for c in CLASSES:
        m = where == c
        if m.any():
            print(f"  {c:5s} {m.sum():3d} ({m.mean():4.0%})  deviation median {np.median(val[m]):.2f}%, "
                  f"largest {val[m].max():.2f}%")
    level = np.array([str(r[1]) for r in rows])
    for lv in sorted(set(level), key=lambda v: float(v) if v else 0.0):
        m = level == lv
        print(f"  b/dx {lv}: " + ", ".join(f"{c} {np.sum(m & (where == c))}" for c in CLASSES)
              + f"; the largest {val[m].max():.2f}% ({where[m][np.argmax(val[m])]})")
    top = np.argsort(val)[::-1][:10]
    print("  the 10 largest: " + ", ".join(f"{val[k]:.2f}% {where[k]}" for k in top))


if __name__ == "__main__":
    main()
