#!/usr/bin/python3
"""Larger time steps at equal accuracy on the flagship: the viscous and the
acoustic coefficient of fix sph/tvf (dt/viscous, dt/acoustic; the reference
step, dt/reference 0.25 and, since the night of 17 Dec 2026,
dt/reference/viscous 0.125, is the default) against METHOD.md's step
("default" below: dt/acoustic 0.25 dt/viscous 0.125, stated explicitly).

    source build/env.sh
    /usr/bin/python3 bench/step_scan.py [--lmp LMP] [--only NAME ...]

Each case runs examples/ellipse/in.ellipse from the deck's start (X0 2,
Y0 0.2 d, theta0 0) to a short end time, before the body's first half turn
(where a twin started 1e-6 d higher stays within 1e-6 of it), once with the
default step and once per step setting; the table gives the steps per unit
time and |dY|/d, |dtheta|, |dOmega| at the end against the default run
(interpolated to the same time); "half" (half the default step, below the
reference step and so with METHOD.md's step-tied shift and reset) shows the
default's own time-step error plus that change.
Run directories and the table: bench/results/steps/ (a finished run is not
repeated).  On one core: about 40 minutes in all (b/dx 20 dominates).
"""
import argparse
import json
import os
import pathlib
import re
import sys

import numpy as np

from sph_slip import launch

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
DECK = ROOT / "examples" / "ellipse" / "in.ellipse"
COMMON = ROOT / "examples" / "common" / "ellipse_channel.lmp"
OUT = HERE / "results" / "steps"

# "default" is METHOD.md's step (dt/acoustic 0.25, dt/viscous 0.125: the
# fix's default until 17 Dec 2026), written out so that the comparison does
# not move with the fix's default; "fixdefault" is the fix's current default
METHOD = "dt/acoustic 0.25 dt/viscous 0.125"
SETTINGS = {
    "default": METHOD,
    "twin": METHOD,                              # Y0 + 1e-6 d: the noise floor
    # half the default step (below the reference step, so with METHOD's
    # step-tied shift and reset: the integrator's error plus that change)
    "half": "dt/viscous 0.0625 dt/acoustic 0.125",
    "visc0.25": "dt/acoustic 0.25 dt/viscous 0.25",
    "visc0.35": "dt/acoustic 0.25 dt/viscous 0.35",
    "visc0.5": "dt/acoustic 0.25 dt/viscous 0.5",
    "ac0.5": "dt/acoustic 0.5 dt/viscous 0.125",
    "ac0.5_visc0.35": "dt/acoustic 0.5 dt/viscous 0.35",
    "ac0.8_visc0.35": "dt/acoustic 0.8 dt/viscous 0.35",
    "fixdefault": "",
}
CASES = [
    # name, deck variables, settings
    ("b1.4_Re1_res5", dict(beta=1.4, Re=1, res=5, tend=0.5),
     ["default", "twin", "half", "visc0.25", "visc0.35", "visc0.5", "ac0.5_visc0.35"]),
    ("b1.4_Re10_res10", dict(beta=1.4, Re=10, res=10, tend=0.5),
     ["default", "twin", "half", "ac0.5", "visc0.35", "ac0.5_visc0.35", "ac0.8_visc0.35"]),
    ("b1.4_Re10_res20", dict(beta=1.4, Re=10, res=20, tend=0.25),
     ["default", "ac0.5_visc0.35"]),
]
DT = re.compile(r"fix sph/tvf: timestep (\S+) = ")


def run(lmp, case, setting, vars_):
    wd = OUT / case / setting
    v = dict(vars_, common=str(COMMON), fluid_opts=SETTINGS[setting])
    if setting == "twin":
        v["Y0"] = 0.2 + 1e-6
    # a finished run is not repeated (sph_slip.launch's cache, launch.json)
    r = launch.run(DECK, wd, v, lmp=lmp, screen="none", cache=True, check=True,
                   force=not (wd / "traj.dat").exists())
    (wd / "wall.txt").write_text(f"{r.wall:.1f}\n")
    return wd


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--lmp", default=os.environ.get("SPH_SLIP_LMP", str(ROOT / "build" / "lammps-build" / "lmp")))
    ap.add_argument("--only", nargs="*", default=[])
    a = ap.parse_args()
    os.environ["LD_LIBRARY_PATH"] = str(pathlib.Path(a.lmp).resolve().parent) + ":" + os.environ.get("LD_LIBRARY_PATH", "")
    rows = []
    for name, vars_, settings in CASES:
        if a.only and name not in a.only:
            continue
        ref = None
        for s in settings:
            wd = run(a.lmp, name, s, vars_)
            d = np.loadtxt(wd / "traj.dat")
            log = (wd / "log.lammps").read_text()
            dts = DT.findall(log)
            if not dts:
                raise SystemExit(f"{wd}/log.lammps: no 'fix sph/tvf: timestep' line (the deck "
                                 "must use dt/auto with a step other than the timestep command's)")
            dt = float(dts[-1])
            warn = log.count("WARNING: Fix sph/tvf") + log.count("WARNING: Fix rigid/ellipse")
            if ref is None:
                ref = d
            # both at the last time both reached (the output times differ with dt)
            t1 = min(ref[-1, 0], d[-1, 0])
            e = np.array([np.interp(t1, d[:, 0], d[:, k]) - np.interp(t1, ref[:, 0], ref[:, k])
                          for k in range(d.shape[1])])
            row = dict(case=name, setting=s, steps_per_time=round(1 / dt), t=float(t1),
                       dY=abs(e[2]), dtheta_deg=abs(np.degrees(e[3])), dOmega=abs(e[6]),
                       warnings=warn, wall_s=float((wd / "wall.txt").read_text()))
            rows.append(row)
            print(f"{name:18s} {s:16s} steps/t {row['steps_per_time']:7d}  t {row['t']:.4g}  "
                  f"dY/d {row['dY']:.2e}  dtheta {row['dtheta_deg']:.3f} deg  dOmega {row['dOmega']:.2e}  "
                  f"warnings {warn}  {row['wall_s']:.0f} s", flush=True)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "steps.json").write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    sys.exit(main())
