#!/usr/bin/python3
"""Stability map: where do the method variants of SPH_SLIP fail?

    source build/env.sh
    /usr/bin/python3 bench/stability_map.py [--only SCENE ...] [--variants V ...]
                                            [--force] [--plot-only] [--list] [--rst]

Runs a set of coarse, short scenes (Taylor-Green at Re 1000, high-Re and
slip channels, a crowded wall, the ellipse at beta 1.1 with unilateral slip,
time steps above the limit) under a set of method variants (baseline,
transport no, reset 0, reset 1, chifac 1, transport no + chifac 1, guard 0,
wall interaction off), one lmp process at a time on 1 MPI rank, and judges
every run by explicit criteria (CRITERIA below).  Resumable: a run whose
result.json exists with the same parameters is not run again (--force
re-runs).  Writes bench/results/stability_map.csv and
doc/figures/stability_map.png; the run directories are in
bench/results/stability_runs/<scene>/<variant>/ (stdout, log, series.dat).
doc/stability.rst describes the criteria and the results.
"""
import argparse
import csv
import fnmatch
import hashlib
import json
import math
import os
import pathlib
import re
import subprocess
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "python"))
from sph_slip.runner import parse_health  # noqa: E402
DECKS = HERE / "stability"
DIAG = DECKS / "diag.lmp"
CHANNEL_COMMON = ROOT / "examples" / "common" / "channel.lmp"
ELLIPSE_COMMON = ROOT / "examples" / "common" / "ellipse_channel.lmp"
LMP = os.environ.get("SPH_SLIP_LMP", str(ROOT / "build" / "lammps-build" / "lmp"))
RESULTS = HERE / "results"
WORK = RESULTS / "stability_runs"
CSV = RESULTS / "stability_map.csv"
FIGURE = ROOT / "doc" / "figures" / "stability_map.png"

# ---------------------------------------------------------------------------
# criteria
# ---------------------------------------------------------------------------

DRHO_MAX = 0.03        # max |rho/rho0 - 1| of the fluid (weakly compressible: Mach 0.1 gives ~1%)
KE_BLOWUP = 10.0       # KE above 10 x the scene's reference kinetic energy
KE_RISE = 1.05         # decaying flows only: KE above 1.05 x the exact decay (5 x Ma^2)
CLOSE = 0.5            # disorder: a fluid pair closer than 0.5 dx

CRITERIA = {
    # name: (priority for equal times, description)
    "NaN": (0, "fix sph/tvf stopped at a non-finite velocity or density, or nan/inf in the output"),
    "drift": (0, "fix sph/tvf stopped a particle that would drift beyond the kernel support in one step"),
    "crash": (1, "lmp killed by a signal (e.g. a segmentation fault) without a LAMMPS message"),
    "lost atoms": (2, "LAMMPS stopped with 'Lost atoms' (a particle left the box)"),
    "error": (3, "any other LAMMPS error, or the run did not reach its end time"),
    "overlap": (4, "ellipse-wall gap < 0 (fix rigid/ellipse outputs 10, 11)"),
    "wall crossing": (5, "a fluid particle beyond a wall plane (fluid y < -d or y > d)"),
    "KE blow-up": (6, f"fluid kinetic energy > {KE_BLOWUP:g} x the scene's reference"),
    "density": (7, f"max |rho/rho0 - 1| of the fluid > {DRHO_MAX:g} (or the scene's own bound)"),
    "KE rise": (8, f"decaying flow: kinetic energy > {KE_RISE:g} x the exact decay"),
    "disorder": (9, f"two fluid particles closer than {CLOSE:g} dx (clumping)"),
}

HARD = ("NaN", "drift", "crash", "lost atoms", "error", "wall crossing", "overlap", "KE blow-up")

# ---------------------------------------------------------------------------
# method variants
# ---------------------------------------------------------------------------

WALL_OFF = "repulsion no wall/sph no"
VARIANTS = {
    # name: (label, -var overrides; body_opts is appended to the scene's)
    "base": ("baseline", {}),
    "transport_no": ("transport no", {"transport": "no"}),
    "reset0": ("reset 0", {"reset": 0}),
    "reset1": ("reset 1", {"reset": 1}),
    "chi1": ("chifac 1", {"chifac": 1}),
    "transport_no_chi1": ("transport no\n+ chifac 1", {"transport": "no", "chifac": 1}),
    "guard0": ("guard 0", {"guard": 0}),
    "wall_off": ("wall interaction\noff", {"body_opts": WALL_OFF}),
    "kicked": ("density kicked\n(before 17 Dec)", {"fluid_opts": "density kicked"}),
}
BASE = {"transport": "yes", "reset": 10, "chifac": 0}
COMMON_VARIANTS = ["base", "kicked", "transport_no", "reset0", "reset1", "chi1", "transport_no_chi1"]
KIND_VARIANTS = {"tg": COMMON_VARIANTS,
                 "channel": COMMON_VARIANTS + ["guard0"],
                 "ellipse": COMMON_VARIANTS + ["wall_off"]}

# ---------------------------------------------------------------------------
# scenes
# ---------------------------------------------------------------------------


class Scene:
    """One deck with its variables, the reference kinetic energy ke_ref(t)
    and the geometry the criteria need."""

    def __init__(self, name, label, kind, vars_, ke_ref, d=None, dx=None, drho_max=DRHO_MAX,
                 ke_rise=False, variants=None, note=""):
        self.name, self.label, self.kind, self.vars = name, label, kind, dict(vars_)
        self.dx = dx
        self.ke_ref, self.d, self.drho_max, self.ke_rise = ke_ref, d, drho_max, ke_rise
        self.variants = list(variants or KIND_VARIANTS[kind])
        self.note = note

    @property
    def deck(self):
        return DECKS / {"tg": "in.tg", "channel": "in.channel", "ellipse": "in.ellipse"}[self.kind]

    def run_vars(self, variant):
        v = dict(self.vars)
        v.update(BASE)
        for k, val in VARIANTS[variant][1].items():
            if k == "body_opts":
                v["body_opts"] = (v.get("body_opts", "") + " " + val).strip()
            else:
                v[k] = val
        if self.kind == "channel":
            v.setdefault("guard", 0.5)
            v["common"] = str(CHANNEL_COMMON)
        elif self.kind == "ellipse":
            v["common"] = str(ELLIPSE_COMMON)
        v["diag"] = str(DIAG)
        return v


def tg_scene(name, label, n=40, Re=1000.0, tend=3.0, dtfrac=1.0, **kw):
    # KE of u = (-cos 2pi x sin 2pi y, sin 2pi x cos 2pi y) on the unit box is
    # 1/4 (exactly, on the lattice); it decays as exp(-16 pi^2 t / Re)
    vars_ = dict(n=n, Re=Re, tend=tend, dtfrac=dtfrac, sample=50)
    return Scene(name, label, "tg", vars_, lambda t: 0.25 * np.exp(-16 * np.pi ** 2 * t / Re), dx=1.0 / n,
                 ke_rise=True, **kw)


def _profile(fb, nu, d, Llo, Lup):
    """Coefficients (A, B, C) of the steady slip profile u = A + B s + C s^2,
    s = y + d (METHOD.md section 1); slip lengths absolute, math.inf allowed."""
    C = -fb / (2 * nu)
    if math.isinf(Lup) and math.isinf(Llo):
        raise ValueError("free slip on both walls has no steady state")
    if math.isinf(Lup):
        return 2 * fb * Llo * d / nu, 2 * fb * d / nu, C
    if math.isinf(Llo):  # mirror s -> 2d - s of the profile with the walls swapped
        A, B, C = _profile(fb, nu, d, Lup, Llo)
        return A + 2 * d * B + 4 * d * d * C, -B - 4 * d * C, C
    S = 2 * d + Llo + Lup
    B = 2 * fb * d * (Lup + d) / (nu * S)
    return B * Llo, B, C


def _lattice_ke(coef, d, dx, Lx):
    """0.5 sum m u^2 over the fluid lattice (rho0 = 1, m = dx^2)."""
    A, B, C = coef
    s = (np.arange(round(2 * d / dx)) + 0.5) * dx
    u = A + B * s + C * s * s
    return 0.5 * dx * dx * round(Lx / dx) * float(np.sum(u * u))


def channel_scene(name, label, N=30, nu=1.0, Llo=0.0, Lup=0.0, start="rest", umax=1.0,
                  tend=1.0, fby=0.0, Lxfac=2.0, dtfrac=1.0, fb=None, c=10.0, u0=0.0, **kw):
    """Walls at y = +-1.  start: 'rest' or 'steady' (the analytic slip profile,
    body force scaled so that its largest velocity is umax) or 'plug' (uniform
    u0, free slip on both walls: u = u0 + fb t)."""
    d = 1.0
    dx = 2 * d / N
    Lx = round(Lxfac * d / dx) * dx
    mass = 2 * d * Lx
    if start == "plug":
        fb = 0.5 if fb is None else fb
        coef = (u0, 0.0, 0.0)
        ke_ref = lambda t: 0.5 * mass * (u0 + fb * np.asarray(t)) ** 2
    else:
        if fb is None:  # scale so that the steady profile peaks at umax
            A, B, C = _profile(1.0, nu, d, Llo, Lup)
            s = np.linspace(0, 2 * d, 2001)
            fb = umax / np.max(A + B * s + C * s * s)
        coef = _profile(fb, nu, d, Llo, Lup)
        ke_s = _lattice_ke(coef, d, dx, Lx)
        ke_ref = lambda t: ke_s + 0 * np.asarray(t)
        if start == "rest":
            coef = (0.0, 0.0, 0.0)
    fmt = lambda L: "inf" if math.isinf(L) else repr(float(L))
    vars_ = dict(N=N, Lxfac=Lxfac, nu=nu, fb=fb, fby=fby, c=c, Llo=fmt(Llo), Lup=fmt(Lup),
                 uA=coef[0], uB=coef[1], uC=coef[2], tend=tend, dtfrac=dtfrac, sample=50)
    return Scene(name, label, "channel", vars_, ke_ref, d=d, dx=dx, **kw)


def crowd_scene(name, label, g=25.0, tend=1.0, **kw):
    """The crowded-wall scene of unittest/python/test_slip_validation.py
    (N = 20, box 10 dx, fb = 2, body force g toward the lower wall, c = 10).
    Its own bounds, as that test derives them: the hydrostatic compression
    eps = g d / c^2 makes the density at the wall deviate by
    eps/sinh(eps) e^eps - 1 (doubled by the overshoot of a start from rest),
    and the kinetic energy is bounded by the Poiseuille energy of the x flow
    plus half the potential energy released at hydrostatic equilibrium."""
    N, c, fb, nu, d = 20, 10.0, 2.0, 1.0, 1.0
    dx = 2 * d / N
    Lx = 10 * dx
    eps = g * d / c ** 2
    static = eps / math.sinh(eps) * math.exp(eps) - 1
    U0 = fb * d ** 2 / (2 * nu)
    ke_x = 0.5 * Lx * U0 ** 2 * 16 / 15 * d
    yc = -(d / math.tanh(eps) - d / eps)
    ke_y = 0.5 * (2 * d * Lx) * g * abs(yc)
    sc = channel_scene(name, label, N=N, nu=nu, fb=fb, fby=-g, c=c, Lxfac=Lx / d, tend=tend,
                       drho_max=2 * static, **kw)
    sc.ke_ref = lambda t: ke_x + ke_y + 0 * np.asarray(t)
    return sc


def ellipse_scene(name, label, beta=1.1, Re=1.0, Lup=0.0, Llo=0.0, res=5, tend=1.0, Y0=0.2,
                  theta0=0.0, body_opts="", cfac=10.0, dtfrac=1.0, csound=None, **kw):
    """examples/common/ellipse_channel.lmp; Lup, Llo in units of d.  Reference
    kinetic energy: the steady slip profile of the channel without the ellipse."""
    a, alpha, nu = 0.5, 2.0, 1.0
    b = a / alpha
    d = beta * a
    ncross = round(d / (b / res))
    dx = d / ncross
    Lx = round(10 * a / dx) * dx
    fb = Re * nu * nu / (d * d * a)
    ke_s = _lattice_ke(_profile(fb, nu, d, Llo * d, Lup * d), d, dx, Lx)
    vars_ = dict(beta=beta, Re=Re, Lup=Lup, Llo=Llo, res=res, tend=tend, Y0=Y0, theta0=theta0,
                 cfac=cfac, dtfrac=dtfrac, sample=20)
    if body_opts:
        vars_["body_opts"] = body_opts
    if csound is not None:     # a given sound speed instead of the scene's criteria
        vars_["csound"] = csound
    return Scene(name, label, "ellipse", vars_, lambda t: ke_s + 0 * np.asarray(t), d=d, dx=dx, **kw)


def scenes():
    inf = math.inf
    s = [
        tg_scene("tg_re1000", "Taylor-Green\nRe 1000, 40x40", tend=5.0),
        channel_scene("chan_re1000", "channel Re 1000\n(laminar start)", nu=0.001, start="steady",
                      tend=10.0),
        channel_scene("chan_slip10", "channel\nL = 10 d both walls", Llo=10.0, Lup=10.0,
                      start="steady"),
        channel_scene("chan_slip1e6_up", "channel\nL_up = 1e6 d, L_lo = 0", Lup=1e6,
                      start="steady"),
        channel_scene("chan_slipinf_up", "channel\nL_up = inf, L_lo = 0", Lup=inf,
                      start="steady"),
        channel_scene("chan_slipinf_both", "channel, free slip\nboth walls (plug)", Lup=inf,
                      Llo=inf, start="plug", u0=0.5, fb=0.5),
        crowd_scene("chan_crowd15", "channel, g = 15\ntoward the lower wall", g=15.0),
        crowd_scene("chan_crowd", "channel, g = 25\ntoward the lower wall"),
        # the scene's own sound speed is 40 here (cfac times the peak 4 U0 of
        # the slip profile); csound 10 is the c = 10 U0
        # of the versions before 17 Dec 2026
        ellipse_scene("ell_b11_slip", "ellipse beta 1.1\nL_up = 1e6 d, c = 10 U0", Lup=1e6, tend=2.0,
                      csound=10.0),
        ellipse_scene("ell_b11_slip_c40", "ellipse beta 1.1\nL_up = 1e6 d, c = 40 U0", Lup=1e6,
                      tend=2.0),
        ellipse_scene("ell_b11_pressed", "ellipse beta 1.1\nL_up = 100 d, force 40, c = 10", Lup=100,
                      Y0=0.0, theta0=30.0, tend=1.2, body_opts="force 0 -40", csound=10.0),
    ]
    for f in (1.5, 2.0, 4.0):
        s.append(tg_scene(f"tg_re1000_dt{f:g}", f"Taylor-Green Re 1000\ndtfrac {f:g} (acoustic)",
                          tend=1.0, dtfrac=f))
    for f in (1.5, 2.0, 4.0, 8.0):
        s.append(channel_scene(f"chan_re1_dt{f:g}", f"channel Re 1\ndtfrac {f:g} (viscous)",
                               tend=0.5, dtfrac=f))
    for f in (1.5, 2.0, 4.0):
        s.append(ellipse_scene(f"ell_b14_dt{f:g}", f"ellipse beta 1.4 Re 1, b/dx 3\ndtfrac {f:g} (viscous)",
                               beta=1.4, res=3, tend=1.0, dtfrac=f))
    return s


# ---------------------------------------------------------------------------
# running and judging
# ---------------------------------------------------------------------------

def _key(vars_):
    return hashlib.sha1(json.dumps(vars_, sort_keys=True, default=str).encode()).hexdigest()[:12]


def lammps_build():
    """sha1 (12 digits) and modification time of the liblammps that lmp uses,
    so that every result names the build it was run with."""
    lib = pathlib.Path(LMP).resolve().parent / "liblammps.so"
    if not lib.exists():
        return "unknown"
    lib = lib.resolve()
    h = hashlib.sha1(lib.read_bytes()).hexdigest()[:12]
    return f"{h} {time.strftime('%Y-%m-%d %H:%M:%S', time.gmtime(lib.stat().st_mtime))} UTC"


def run_lmp(deck, vars_, wd, timeout=600):
    """One lmp process, 1 MPI rank, in wd; returns (returncode, stdout, seconds)."""
    cmd = [LMP, "-in", str(deck), "-log", "log.lammps", "-echo", "none"]
    for k, v in vars_.items():
        cmd += ["-var", str(k), str(v)]
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("PMIX", "OMPI_COMM", "OMPI_MCA_ess"))}
    t0 = time.time()
    try:
        res = subprocess.run(cmd, cwd=wd, capture_output=True, text=True, timeout=timeout, env=env)
        rc, out = res.returncode, res.stdout + res.stderr
    except subprocess.TimeoutExpired as err:
        o = err.stdout or ""
        if isinstance(o, bytes):
            o = o.decode(errors="replace")
        rc, out = -9, o + f"\nTIMEOUT after {timeout} s\n"
    return rc, out, time.time() - t0


def load_table(path, ncol):
    """The rows of a whitespace table with ncol numbers (comment lines and
    partial or non-numeric lines skipped), as an (n, ncol) array."""
    if not path.exists():
        return np.zeros((0, ncol))
    rows = []
    for line in path.read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        try:
            vals = [float(x) for x in line.split()]
        except ValueError:
            continue
        if len(vals) == ncol:
            rows.append(vals)
    return np.array(rows).reshape(-1, ncol)


def load_series(path):
    """series.dat of bench/stability/diag.lmp (9 columns)."""
    return load_table(path, 9)


def judge(scene, rc, out, series, tend):
    """Apply CRITERIA to one run: its return code, stdout and series.dat rows
    (time KE drho crowd ymin ymax gap_lo gap_up Nfluid).  Returns a dict with
    status ('stable'/'unstable'), the failures [(name, time, detail)] sorted by
    time, and the measured extremes."""
    fails = []
    t = series[:, 0] if len(series) else np.zeros(0)
    t_last = float(t[-1]) if len(t) else 0.0
    m = re.search(r"timestep ([0-9.eE+-]+) = ", out)
    dt = float(m.group(1)) if m else float("nan")

    err = re.search(r"^ERROR.*$", out, re.M)
    if "non-finite velocity or density" in out:
        m = re.search(r"atom (\d+) has a non-finite velocity or density at step (\d+)", out)
        step = int(m.group(2)) if m else None
        tf = step * dt if step is not None and math.isfinite(dt) else t_last
        fails.append(("NaN", tf, f"fix sph/tvf: atom {m.group(1)} non-finite at step {step}"
                      if m else "fix sph/tvf: non-finite velocity or density"))
    m = re.search(r"atom (\d+) would drift ([0-9.eE+-]+) kernel supports in one step at step (\d+)", out)
    if m:
        step = int(m.group(3))
        fails.append(("drift", step * dt if math.isfinite(dt) else t_last,
                      f"fix sph/tvf: atom {m.group(1)} would drift {m.group(2)} r_c at step {step}"))
    if len(series) and not np.all(np.isfinite(series[:, :6])):
        k = int(np.flatnonzero(~np.all(np.isfinite(series[:, :6]), axis=1))[0])
        fails.append(("NaN", float(t[k]), "nan/inf in the sampled output"))
    if re.search(r"\b-?nan\b", out.split("Step", 1)[-1], re.I) and not any(f[0] == "NaN" for f in fails):
        fails.append(("NaN", t_last, "nan in the thermo output"))
    if "Lost atoms" in out:
        m = re.search(r"Lost atoms: original (\d+) current (\d+)", out)
        fails.append(("lost atoms", t_last, f"{m.group(1)} -> {m.group(2)} atoms" if m else "lost atoms"))
    reached = re.search(r"stability: reached t = ([0-9.eE+-]+)", out)
    if not fails and rc < 0 and "TIMEOUT" not in out:
        sig = {-11: "SIGSEGV", -6: "SIGABRT", -9: "SIGKILL", -7: "SIGBUS"}.get(rc, f"signal {-rc}")
        fails.append(("crash", t_last, f"lmp killed by {sig} after t = {t_last:.4g}, no LAMMPS message"))
    if not fails and (rc != 0 or not reached):
        msg = err.group(0)[:160] if err else f"return code {rc}, end time not reached"
        if "TIMEOUT" in out:
            msg = "timeout"
        fails.append(("error", t_last, msg))

    res = dict(dt=dt, t_last=t_last, tend=tend, reached=bool(reached))
    if len(series):
        ke, drho, crowd, ymin, ymax, g1, g2 = (series[:, i] for i in range(1, 8))
        fin = np.isfinite(series[:, :8]).all(axis=1)
        ke_ref = np.asarray(scene.ke_ref(t), dtype=float)
        ratio = ke / ke_ref
        res.update(drho_max=float(np.nanmax(drho)), ke_ratio_max=float(np.nanmax(ratio)),
                   crowd_max=float(np.nanmax(crowd)), ymin=float(np.nanmin(ymin)),
                   ymax=float(np.nanmax(ymax)), gap_min=float(np.nanmin(np.minimum(g1, g2))))

        def first(mask, name, detail):
            mask = mask & fin
            if mask.any():
                k = int(np.flatnonzero(mask)[0])
                fails.append((name, float(t[k]), detail(k)))

        if scene.d is not None:
            first((ymin < -scene.d) | (ymax > scene.d), "wall crossing",
                  lambda k: f"fluid y in [{ymin[k]:.4g}, {ymax[k]:.4g}], walls at +-{scene.d:g}")
        if scene.kind == "ellipse":
            first(np.minimum(g1, g2) < 0, "overlap", lambda k: f"gap {min(g1[k], g2[k]):.4g}")
        first(ratio > KE_BLOWUP, "KE blow-up", lambda k: f"KE/ref {ratio[k]:.3g}")
        first(drho > scene.drho_max, "density",
              lambda k: f"max|rho/rho0-1| {drho[k]:.3g} > {scene.drho_max:.3g}")
        if scene.ke_rise:
            first(ratio > KE_RISE, "KE rise", lambda k: f"KE/exact {ratio[k]:.4g}")
        first(crowd > 0, "disorder", lambda k: f"{int(crowd[k])} neighbour(s) closer than {CLOSE:g} dx")
        if scene.d is not None:  # deepest fluid particle beyond a wall plane, in dx
            dx = scene.dx
            res["penetration_dx"] = float(max(0.0, np.nanmax(np.maximum(-scene.d - ymin,
                                                                       ymax - scene.d)))) / dx
        half = t >= 0.5 * t_last
        res["drho_max_2nd_half"] = float(np.nanmax(drho[half])) if half.any() else float("nan")
    fails.sort(key=lambda f: (f[1], CRITERIA[f[0]][0]))
    res["failures"] = fails
    # the failure the map shows: the most severe one (CRITERIA order)
    res["primary"] = min(fails, key=lambda f: CRITERIA[f[0]][0]) if fails else None
    res["status"] = "unstable" if fails else "stable"
    # 'hard': the run broke (stopped, or left the physical state space);
    # 'limit': it ran through but exceeded an accuracy limit of the method
    res["severity"] = ("" if not fails else
                       "hard" if any(f[0] in HARD for f in fails) else "limit")
    res["error_line"] = err.group(0)[:200] if err else ""
    # what the package's health check (fix sph/tvf keyword check, with fix
    # rigid/ellipse) said itself: the first step of each kind of finding, so
    # a silent failure shows whether the package reported it
    said = {}
    for f in parse_health(out):
        said.setdefault(f["kind"], f["step"])
    res["reported"] = {k: v * dt if math.isfinite(dt) else None for k, v in said.items()}
    return res


def collect(scene, variant, work=WORK):
    """The finished run of scene x variant, judged again from its files (so
    that a change of the criteria needs no re-run); None if not run with the
    current parameters."""
    wd = work / scene.name / variant
    rfile = wd / "result.json"
    if not rfile.exists():
        return None
    old = json.loads(rfile.read_text())
    if old.get("key") != _key(scene.run_vars(variant)):
        return None
    res = judge(scene, old["rc"], (wd / "stdout.txt").read_text(), load_series(wd / "series.dat"),
                float(old["tend"]))
    for k in ("scene", "variant", "key", "rc", "seconds", "vars"):
        res[k] = old[k]
    res["build"] = old.get("build", "unknown")
    return res


def run_case(scene, variant, work=WORK, force=False, timeout=600):
    """Run (or reuse) one scene x variant; returns the result dict."""
    vars_ = scene.run_vars(variant)
    key = _key(vars_)
    wd = work / scene.name / variant
    rfile = wd / "result.json"
    if rfile.exists() and not force:
        old = collect(scene, variant, work)
        if old is not None:
            return old
    wd.mkdir(parents=True, exist_ok=True)
    for f in ("series.dat", "log.lammps"):
        (wd / f).unlink(missing_ok=True)
    build = lammps_build()
    rc, out, sec = run_lmp(scene.deck, vars_, wd, timeout)
    (wd / "stdout.txt").write_text(out)
    res = judge(scene, rc, out, load_series(wd / "series.dat"), float(vars_["tend"]))
    res.update(scene=scene.name, variant=variant, key=key, rc=rc, seconds=round(sec, 1),
               vars={k: str(v) for k, v in vars_.items()}, build=build)
    rfile.write_text(json.dumps(res, indent=1, default=float))
    return res


# ---------------------------------------------------------------------------
# output
# ---------------------------------------------------------------------------

def cell_text(res):
    if res is None:
        return "not run"
    if res["status"] == "stable":
        return "stable"
    name, tf, _ = res["primary"]
    more = len({f[0] for f in res["failures"]}) - 1
    return f"{name}\nt={tf:.3g}" + (f" (+{more})" if more else "")


def write_csv(scs, results, path=CSV):
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = ["scene", "variant", "status", "severity", "failure", "t_fail", "first_failures", "t_last",
            "tend", "dt", "drho_max", "drho_max_2nd_half", "ke_ratio_max", "crowd_max", "ymin", "ymax",
            "penetration_dx", "gap_min", "reported", "seconds", "build", "detail"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for sc in scs:
            for v in VARIANTS:
                if v not in sc.variants:
                    continue
                r = results.get((sc.name, v))
                if r is None:
                    continue
                f, p = r["failures"], r["primary"]
                seen = {}
                for x in f:  # first time of each criterion
                    seen.setdefault(x[0], x[1])
                w.writerow([sc.name, v, r["status"], r["severity"], p[0] if p else "",
                            f"{p[1]:.4g}" if p else "",
                            "; ".join(f"{n} t={t:.4g}" for n, t in seen.items()), f"{r['t_last']:.4g}", r["tend"],
                            f"{r['dt']:.4g}", *(f"{r.get(k, float('nan')):.4g}" for k in
                                                ("drho_max", "drho_max_2nd_half", "ke_ratio_max",
                                                 "crowd_max", "ymin", "ymax", "penetration_dx",
                                                 "gap_min")),
                            "; ".join(f"{k} t={t:.4g}" for k, t in r.get("reported", {}).items()),
                            r["seconds"], r["build"], p[2] if p else ""])


def plot(scs, results, path=FIGURE):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    cols = list(VARIANTS)
    fig, ax = plt.subplots(figsize=(1.45 * len(cols) + 2.6, 0.62 * len(scs) + 1.3))
    colour = {"stable": "#a6d96a", "hard": "#e34a33", "limit": "#fdae61", None: "#ffffff",
              "n/a": "#e0e0e0"}
    for i, sc in enumerate(scs):
        for j, v in enumerate(cols):
            if v not in sc.variants:
                state, text = "n/a", "n/a"
            else:
                r = results.get((sc.name, v))
                state = None if r is None else "stable" if r["status"] == "stable" else r["severity"]
                text = cell_text(r)
            ax.add_patch(Rectangle((j, i), 1, 1, facecolor=colour[state], edgecolor="k", lw=0.5))
            ax.text(j + 0.5, i + 0.5, text, ha="center", va="center", fontsize=6.5)
    ax.set_xlim(0, len(cols))
    ax.set_ylim(len(scs), 0)
    ax.set_xticks(np.arange(len(cols)) + 0.5)
    ax.set_xticklabels([VARIANTS[v][0] for v in cols], fontsize=7)
    ax.xaxis.tick_top()
    ax.set_yticks(np.arange(len(scs)) + 0.5)
    ax.set_yticklabels([sc.label for sc in scs], fontsize=7)
    ax.tick_params(length=0)
    ax.set_title("SPH_SLIP stability map. Green: stable. Unstable, with the most severe failure, the time\n"
                 "it was first seen and (+k) further criteria: red = the run broke (NaN, lost atoms,\n"
                 "wall crossing, overlap, KE blow-up), orange = a limit exceeded (density, KE rise, disorder)",
                 fontsize=8, pad=28)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=150)
    plt.close(fig)


def rst_table(scs, results):
    cols = list(VARIANTS)
    head = ["scene"] + [VARIANTS[v][0].replace("\n", " ") for v in cols]
    rows = []
    for sc in scs:
        row = [sc.label.replace("\n", ", ")]
        for v in cols:
            r = results.get((sc.name, v)) if v in sc.variants else None
            row.append("n/a" if v not in sc.variants else
                       ("--" if r is None else cell_text(r).replace("\n", " ")))
        rows.append(row)
    lines = [".. list-table::", "   :header-rows: 1", ""]
    for row in [head] + rows:
        lines.append("   * - " + row[0])
        lines += [f"     - {c}" for c in row[1:]]
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", nargs="+", default=["*"], help="scene names (glob patterns)")
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    ap.add_argument("--work", type=pathlib.Path, default=WORK)
    ap.add_argument("--force", action="store_true", help="re-run finished runs")
    ap.add_argument("--timeout", type=float, default=600, help="seconds per run")
    ap.add_argument("--plot-only", action="store_true", help="only collect finished runs")
    ap.add_argument("--list", action="store_true", help="list scenes and variants")
    ap.add_argument("--rst", action="store_true", help="print the map as an RST list-table")
    args = ap.parse_args()

    scs = scenes()
    if args.list:
        for sc in scs:
            print(f"{sc.name:20s} {sc.kind:8s} {' '.join(sc.variants)}")
        return
    chosen = [sc for sc in scs if any(fnmatch.fnmatch(sc.name, p) for p in args.only)]
    todo = [(sc, v) for sc in chosen for v in args.variants if v in sc.variants]
    results = {}
    for sc in scs:  # everything finished so far, for the map
        for v in sc.variants:
            r = collect(sc, v, args.work)
            if r is not None:
                results[(sc.name, v)] = r
    if not args.plot_only:
        try:
            from tqdm import tqdm
        except ImportError:  # progress without tqdm
            tqdm = None
        pending = [(sc, v) for sc, v in todo if args.force or (sc.name, v) not in results]
        print(f"{len(todo)} runs selected, {len(todo) - len(pending)} already done, {len(pending)} to run")
        bar = tqdm(pending, unit="run") if tqdm else pending
        for i, (sc, v) in enumerate(bar):
            if tqdm:
                bar.set_postfix_str(f"{sc.name}/{v}")
            r = run_case(sc, v, args.work, force=args.force, timeout=args.timeout)
            results[(sc.name, v)] = r
            msg = (f"{sc.name:20s} {v:18s} {r['status']:8s} {r['seconds']:6.1f} s  "
                   + ("; ".join(f"{n} t={t:.3g} ({d})" for n, t, d in r["failures"][:3])))
            if tqdm:
                bar.write(msg)
            else:
                print(f"[{i + 1}/{len(pending)}] {msg}", flush=True)
    write_csv(scs, results)
    plot(scs, results)
    print(f"wrote {CSV.relative_to(ROOT)} and {FIGURE.relative_to(ROOT)} ({len(results)} runs)")
    if args.rst:
        print(rst_table(scs, results))


if __name__ == "__main__":
    main()
