"""The stability map's scenes, method variants, criteria and runs
(bench/stability_map.py draws the map; doc/stability.rst describes it).

Scenes are coarse, short decks of bench/stability/ (Taylor-Green at Re
1000, high-Re and slip channels, a crowded wall, the ellipse at beta 1.1
with unilateral slip, time steps above the limit) under method variants
(VARIANTS), one lmp process at a time on 1 MPI rank (sph_slip.launch), each
run judged by explicit criteria (CRITERIA, :func:`judge`). Resumable: a run
is cached by sph_slip.launch (launch.json, the command and the deck files'
hashes) and judged again from its stored output; result.json holds the
verdict. Run directories: bench/results/stability_runs/<scene>/<variant>/
(stdout.txt, log.lammps, series.dat, launch.json, result.json).
"""
import hashlib
import json
import math
import pathlib
import re
import time

import numpy as np

from . import launch
from .analytic import poiseuille_slip_coefficients
from .runner import parse_health

ROOT = launch.ROOT
HERE = ROOT / "bench"
DECKS = HERE / "stability"
DIAG = DECKS / "diag.lmp"
CHANNEL_COMMON = ROOT / "examples" / "common" / "channel.lmp"
ELLIPSE_COMMON = ROOT / "examples" / "common" / "ellipse_channel.lmp"
RESULTS = HERE / "results"
WORK = RESULTS / "stability_runs"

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
# METHOD.md's time step coefficients (the fix's defaults are twice them):
# the map is of METHOD.md's method, its dtfrac scenes in units of its step
BASE = {"transport": "yes", "reset": 10, "chifac": 0, "dtac": 0.25, "dtvisc": 0.125}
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
    s = y + d (METHOD.md section 1; sph_slip.analytic.poiseuille_slip_coefficients);
    slip lengths absolute, math.inf allowed."""
    return poiseuille_slip_coefficients(d, fb, nu, Llo, Lup)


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
    """A short name of a run's variables (result.json's key)."""
    return hashlib.sha1(json.dumps(vars_, sort_keys=True, default=str).encode()).hexdigest()[:12]


def lammps_build():
    """sha1 (12 digits) and modification time of the liblammps that lmp uses,
    so that every result names the build it was run with."""
    lib = pathlib.Path(launch.lmp_path()).resolve().parent / "liblammps.so"
    if not lib.exists():
        return "unknown"
    lib = lib.resolve()
    h = hashlib.sha1(lib.read_bytes()).hexdigest()[:12]
    return f"{h} {time.strftime('%Y-%m-%d %H:%M:%S', time.gmtime(lib.stat().st_mtime))} UTC"


RUN_KW = dict(echo="none")      # the command-line keywords of every run


def run_lmp(deck, vars_, wd, timeout=600, force=False):
    """One lmp process, 1 MPI rank, in wd (sph_slip.launch, cached; a failed
    run too); returns (returncode, stdout + stderr, seconds, cached)."""
    r = launch.run(deck, wd, vars_, timeout=timeout, cache=True, cache_failures=True,
                   force=force, **RUN_KW)
    return r.rc, r.stdout + r.stderr, r.wall, r.cached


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
    """The finished run of scene x variant, judged again from its stored
    output (so that a change of the criteria needs no re-run); None if not
    run with the current command and deck files (sph_slip.launch's cache)."""
    wd = pathlib.Path(work) / scene.name / variant
    vars_ = scene.run_vars(variant)
    r = launch.lookup(scene.deck, wd, vars_, **RUN_KW)
    if r is None:
        return None
    return _judged(scene, variant, vars_, wd, r.rc, r.stdout + r.stderr, r.wall)


def _judged(scene, variant, vars_, wd, rc, out, sec):
    res = judge(scene, rc, out, load_series(wd / "series.dat"), float(vars_["tend"]))
    res.update(scene=scene.name, variant=variant, key=_key(vars_), rc=rc, seconds=round(sec, 1),
               vars={k: str(v) for k, v in vars_.items()})
    old = wd / "result.json"
    res["build"] = json.loads(old.read_text()).get("build", "unknown") if old.exists() else "unknown"
    return res


def run_case(scene, variant, work=WORK, force=False, timeout=600):
    """Run (or reuse) one scene x variant; returns the result dict (also in
    result.json of its directory)."""
    vars_ = scene.run_vars(variant)
    wd = pathlib.Path(work) / scene.name / variant
    if not force:
        old = collect(scene, variant, work)
        if old is not None:
            return old
    wd.mkdir(parents=True, exist_ok=True)
    for f in ("series.dat", "log.lammps"):
        (wd / f).unlink(missing_ok=True)
    build = lammps_build()
    rc, out, sec, _ = run_lmp(scene.deck, vars_, wd, timeout, force=True)
    (wd / "stdout.txt").write_text(out)
    res = _judged(scene, variant, vars_, wd, rc, out, sec)
    res["build"] = build
    (wd / "result.json").write_text(json.dumps(res, indent=1, default=float))
    return res
