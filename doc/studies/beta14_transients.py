#!/usr/bin/python3
"""Scenario 1's transients (issue 15): beta 1.4, Re 10, from rest at
(X0, Y0, theta0) = (2 d, 0.2 d, 0), equal slip L on both walls, L/d = 0,
0.1, 0.4, to t = 20 at b/dx 5 (the coarse level) and the default step, with
a dump every 100 steps. Draws, into doc/figures/:

* transients_beta14.png: X/d, Y/d, theta, Omega against t for the three L;
* pressure_beta14_L<L>.png: the pressure map at t = 20, the mean of the
  last 20 frames (0.5 time units) moving with the body's x;
* surface_beta14_L<L>.png: the surface pressure at t = 20, the mean of the
  same frames at body-fixed angles.

With --scenario 3 it runs scenario 3's transients instead (slip on the
ellipse only, L_e/a = 0, 0.1, 1, no-slip walls; no dumps) and draws
transients_beta14_le.png only.

Single frames carry the acoustic noise of weakly compressible SPH (about
+-1 in units of rho0 U0^2/2 at this level): the means are what the figures
show. Not run in CI (about 4 minutes a case on one core).

    source build/env.sh
    /usr/bin/python3 doc/studies/beta14_transients.py [--outdir runs_beta14] [--skip-runs]
    /usr/bin/python3 doc/studies/beta14_transients.py --scenario 3 --outdir runs_beta14_le
"""
import argparse
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
FIG = ROOT / "doc" / "figures"
LS = ("0.0", "0.1", "0.4")    # scenario 1: L/d on both walls
LES = ("0.0", "0.1", "1.0")   # scenario 3: L_e/a on the ellipse


def cli(*args):
    subprocess.run([sys.executable, "-m", "sph_slip", *map(str, args)], check=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--outdir", default="runs_beta14")
    ap.add_argument("--skip-runs", action="store_true", help="only draw (the runs exist)")
    ap.add_argument("--average", type=int, default=20)
    ap.add_argument("--scenario", type=int, choices=(1, 3), default=1)
    a = ap.parse_args()
    out = pathlib.Path(a.outdir)
    if a.scenario == 3:
        for Le in LES:
            if not a.skip_runs:
                cli("run", "-o", out / f"Le{Le}", "-p", "beta=1.4", "-p", "Re=10", "-p", "res=5",
                    "-p", "Lup=0", "-p", "Llo=0", "-p", f"Le={Le}", "-p", "X0=2", "-p", "Y0=0.2",
                    "-p", "theta0=0", "-p", "tend=20")
        cli("plot", "trajectory", *[out / f"Le{Le}" for Le in LES], "--label", "Le",
            "-o", FIG / "transients_beta14_le.png")
        return
    for L in LS:
        if not a.skip_runs:
            cli("run", "-o", out / f"L{L}", "-p", "beta=1.4", "-p", "Re=10", "-p", "res=5",
                "-p", f"Lup={L}", "-p", f"Llo={L}", "-p", "X0=2", "-p", "Y0=0.2", "-p", "theta0=0",
                "-p", "tend=20", "-p", "dump=100")
        dump = out / f"L{L}" / "flow.dump"
        tag = L.replace(".", "")
        cli("plot", "pressure", dump, "--average", a.average, "-o", FIG / f"pressure_beta14_L{tag}.png")
        cli("plot", "surface", dump, "--average", a.average, "-o", FIG / f"surface_beta14_L{tag}.png")
    cli("plot", "trajectory", *[out / f"L{L}" for L in LS], "--label", "Lup",
        "-o", FIG / "transients_beta14.png")


if __name__ == "__main__":
    main()
