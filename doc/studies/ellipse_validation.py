#!/usr/bin/python3
"""Validation runs of fix rigid/ellipse (doc/validation_ellipse.rst, not run in CI).

Cases (unittest/python/decks/in.cylinder_couette and examples/ellipse/in.ellipse):
  cylinder   free circular cylinder (R = 0.5, R/dx = 5) at the centre of Couette
             flow, gamma = 0.2, walls at 10 R, period 20 R, to t = 4
  jeffery    free 2:1 ellipse (a = 0.5, b/dx = 5), walls at 6 a, period 20 a,
             gamma = 0.6, to t = 21 (past theta = -3 pi/2)
  jeffery_slip  the same with slip length L_e = 0.2 a on the ellipse, to t = 8
             (fitted band, the scene's default with slip); jeffery_slip_traction
             the same with navier traction
  wall_on / wall_off  beta = 1.1, free slip on the upper wall, the ellipse
             pressed onto the lower wall by a force of 40, with and without the
             wall interaction, to t = 1.2, at METHOD.md's step (dtac 0.25,
             dtvisc 0.125: at its soft csound 10 the scene has no stable larger step;
             at the scene's own c the default runs, doc/integration.rst)

Runs are resumable (a case that sph_slip.launch has cached, launch.json, is not re-run) and sequential.
Writes doc/figures/ellipse_rotation.png, ellipse_jeffery.png, ellipse_wall.png and
prints the figures the doc page quotes.

    source build/env.sh
    /usr/bin/python3 doc/studies/ellipse_validation.py [--work DIR] [--only CASE ...]
"""
import argparse
import pathlib

import numpy as np

from sph_slip import analytic, launch

ROOT = pathlib.Path(__file__).resolve().parents[2]
COMMON = ROOT / "examples" / "common" / "ellipse_channel.lmp"
COUETTE = ROOT / "unittest" / "python" / "decks" / "in.cylinder_couette"
FLAGSHIP = ROOT / "examples" / "ellipse" / "in.ellipse"
FIG = ROOT / "doc" / "figures"
A, B = 0.5, 0.25

CASES = {
    "cylinder": (COUETTE, dict(beta=10, Lfac=20, U=1.0, tend=4)),
    "jeffery": (COUETTE, dict(alpha=2, beta=6, Lfac=20, U=1.8, tend=21)),
    "jeffery_slip": (COUETTE, dict(alpha=2, beta=6, Lfac=20, U=1.8, Le=0.2, tend=8)),
    "jeffery_slip_traction": (COUETTE, dict(alpha=2, beta=6, Lfac=20, U=1.8, Le=0.2, tend=8,
                                            slip_opts="navier traction")),
    # csound 10 (c = 10 U0): the scene's own c = 40 holds the body off the wall with and without the interaction.
    # METHOD.md's step (dtac 0.25, dtvisc 0.125), as test_ellipse.py's wall-interaction test: pressed with
    # 100 times its weight at this soft c, the body needs it (at the default dtvisc 0.25 the run stops at
    # the drift check at t = 0.63-0.66; at the scene's own c the default runs: doc/integration.rst "The
    # default step")
    "wall_on": (FLAGSHIP, dict(beta=1.1, Lup=100, Y0=0, theta0=30, tend=1.2, csound=10.0,
                               dtac=0.25, dtvisc=0.125, body_opts="force 0 -40")),
    "wall_off": (FLAGSHIP, dict(beta=1.1, Lup=100, Y0=0, theta0=30, tend=1.2, csound=10.0,
                                dtac=0.25, dtvisc=0.125, body_opts="force 0 -40 repulsion no wall/sph no")),
}


def run(case, work):
    deck, vars_ = CASES[case]
    wd = work / case
    # a finished case is not re-run (sph_slip.launch's cache, launch.json)
    res = launch.run(deck, wd, dict(common=COMMON, **vars_), cache=True,
                     cache_failures=case == "wall_off")
    # wall_off ends in LAMMPS' lost-atoms error once the body overlaps the wall
    if res.rc != 0 and not (case == "wall_off" and "Lost atoms" in res.stdout):
        raise RuntimeError(f"{case} failed:\n{res.stdout[-2000:]}")
    return res


def jeffery_omega(theta, gamma):
    return analytic.jeffery_rate(theta, gamma, A, B)


def jeffery_theta(t, gamma):
    """Jeffery angle from theta = 0 at t = 0, continuous."""
    return analytic.jeffery_angle(t, gamma, A, B)


def theta_of(tr):
    t, W = tr[:, 0], tr[:, 3]
    return np.concatenate([[0.0], np.cumsum(0.5 * (W[1:] + W[:-1]) * np.diff(t))])


def crossing(t, th, level):
    k = np.argmax(th < level)
    return t[k - 1] + (level - th[k - 1]) * (t[k] - t[k - 1]) / (th[k] - th[k - 1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--work", default=str(ROOT / "build" / "studies" / "ellipse"))
    ap.add_argument("--only", nargs="*", choices=list(CASES), default=list(CASES))
    args = ap.parse_args()
    work = pathlib.Path(args.work)
    for case in args.only:
        res = run(case, work)
        print(f"{case}: {res.wall:.1f} s")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    FIG.mkdir(exist_ok=True)

    # free cylinder
    tr = np.loadtxt(work / "cylinder" / "traj.dat", comments="#")
    t, W = tr[:, 0], tr[:, 3]
    late = t >= 1.0
    print(f"cylinder: Omega/(gamma/2) = {W[late].mean() / -0.1:.4f} (t >= 1), |Y| max {np.abs(tr[:, 2]).max():.1e}")
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.plot(t, -W / 0.1, label="SPH_SLIP, R/dx = 5")
    ax.axhline(1.0, color="k", lw=0.8, ls="--", label="Stokes: gamma/2")
    ax.axhspan(0.97, 1.03, color="0.9", label="3% band")
    ax.set_xlabel("t")
    ax.set_ylabel("-Omega / (gamma/2)")
    ax.set_ylim(0.8, 1.1)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title("Free cylinder in Couette flow", fontsize=10)
    fig.tight_layout()
    fig.savefig(FIG / "ellipse_rotation.png", dpi=120)

    # Jeffery
    g = 0.6
    tr = np.loadtxt(work / "jeffery" / "traj.dat", comments="#")
    t, W = tr[:, 0], tr[:, 3]
    th = theta_of(tr)
    T_J = analytic.jeffery_period(g, A, B)
    t1, t2 = crossing(t, th, -np.pi / 2), crossing(t, th, -3 * np.pi / 2)
    T = 2 * (t2 - t1)
    after = t >= 2.0
    print(f"jeffery: period {T:.3f} (from theta = -pi/2 to -3pi/2, doubled) vs {T_J:.3f}: {100 * (T / T_J - 1):+.2f}%")
    print(f"jeffery: |Omega| min {np.abs(W[after]).min():.4f} vs {-jeffery_omega(0, g):.4f}, "
          f"max {np.abs(W[after]).max():.4f} vs {-jeffery_omega(np.pi / 2, g):.4f} (t >= 2)")
    trs = np.loadtxt(work / "jeffery_slip" / "traj.dat", comments="#")
    ths = theta_of(trs)
    print(f"jeffery_slip (L_e = 0.2 a): |Omega| max {np.abs(trs[:, 3]).max():.4f} "
          f"(no slip {np.abs(W[t <= trs[-1, 0]]).max():.4f}); theta at t = {trs[-1, 0]:.1f}: "
          f"{ths[-1]:.3f} (no slip {np.interp(trs[-1, 0], t, th):.3f})")
    trt = np.loadtxt(work / "jeffery_slip_traction" / "traj.dat", comments="#")
    print(f"jeffery_slip_traction: |Omega| max {np.abs(trt[:, 3]).max():.4f}; "
          f"theta at t = {trt[-1, 0]:.1f}: {theta_of(trt)[-1]:.3f}")
    fig, axs = plt.subplots(1, 2, figsize=(9, 3.4))
    tj = np.linspace(0, t[-1], 400)
    axs[0].plot(t, th, label="SPH_SLIP, no slip")
    axs[0].plot(trs[:, 0], ths, label="SPH_SLIP, L_e = 0.2 a")
    axs[0].plot(tj, jeffery_theta(tj, g), "k--", lw=0.8, label="Jeffery")
    axs[0].set_xlabel("t")
    axs[0].set_ylabel("theta (rad)")
    axs[0].legend(fontsize=8)
    wrapped = np.mod(th[after], np.pi)
    ths_w = np.mod(ths[trs[:, 0] >= 2.0], np.pi)
    axs[1].plot(wrapped, -W[after], ".", ms=2, label="no slip")
    axs[1].plot(ths_w, -trs[trs[:, 0] >= 2.0, 3], ".", ms=2, label="L_e = 0.2 a")
    tt = np.linspace(0, np.pi, 200)
    axs[1].plot(tt, -jeffery_omega(tt, g), "k--", lw=0.8, label="Jeffery")
    axs[1].set_xlabel("theta mod pi")
    axs[1].set_ylabel("-Omega")
    axs[1].legend(fontsize=8)
    fig.suptitle("2:1 ellipse in Couette flow, b/dx = 5, gamma a^2/nu = 0.15", fontsize=10)
    fig.tight_layout()
    fig.savefig(FIG / "ellipse_jeffery.png", dpi=120)

    # wall approach
    fig, ax = plt.subplots(figsize=(5, 3.2))
    for case, lab in (("wall_on", "wall interaction on"), ("wall_off", "off")):
        tr = np.loadtxt(work / case / "traj.dat", comments="#")
        ax.plot(tr[:, 0], tr[:, 7] / 0.05, label=lab)
        on_rep = tr[tr[:, 9] > 0, 0]
        on_sph = tr[tr[:, 10] > 0, 0]
        print(f"{case}: min gap {tr[:, 7].min():.4f}; repulsion from t = "
              f"{on_rep[0] if len(on_rep) else float('nan'):.3f}, wall SPH from t = "
              f"{on_sph[0] if len(on_sph) else float('nan'):.3f}")
    ax.axhline(0, color="k", lw=0.8)
    ax.axhline(1, color="k", lw=0.5, ls=":", label="repulsion range dr")
    ax.set_xlabel("t")
    ax.set_ylabel("gap to the lower wall / dx")
    ax.legend(fontsize=8)
    ax.set_title("Ellipse pressed onto a wall (beta 1.1)", fontsize=10)
    fig.tight_layout()
    fig.savefig(FIG / "ellipse_wall.png", dpi=120)


if __name__ == "__main__":
    main()
