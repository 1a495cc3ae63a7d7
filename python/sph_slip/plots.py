"""PNG figures of runs and sweeps (matplotlib, Agg canvas, no pyplot state).

Dump figures (a dump path or a loaded :class:`sph_slip.analysis.Dump`, and
its scene.json; the last frame unless ``frame`` is given):
:func:`profile_figure`, :func:`pressure_map_figure`,
:func:`surface_pressure_figure`.
Run figures: :func:`trajectory_figure` (traj.dat files or case directories),
:func:`period_figure` (case directories: one period of each).
Sweep figures (a sweep directory of case directories with result.json):
:func:`phase_diagram_figure`, :func:`equilibrium_figure`.
Each function writes `out` and returns its path.
"""
import json
import math
import pathlib
import re

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse

from . import analysis, runner
from .analytic import poiseuille_slip
from .classify import ALL_TYPES, load_traj

MARKERS = dict(lying="o", standing="s", tumbling="^", leaning="D", rolling="v",
               inclined="P", oscillating="*", unknown="x")
# one colour per motion, so that panels side by side agree
COLORS = dict(lying="C0", standing="C1", tumbling="C2", leaning="C3", rolling="C4",
              inclined="C5", oscillating="C6", unknown="C7")


def _figure(nrows=1, ncols=1, size=(6.0, 4.0), **kw):
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, squeeze=False, **kw)


def _save(fig, out):
    out = pathlib.Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    return out


def _frame(dump, scene, frame):
    if isinstance(dump, analysis.Dump):
        return dump[frame]
    return analysis.load(dump, scene)[frame]


def profile_figure(dump, scene=None, out="profile.png", frame=-1, nbins=None, exclude=None):
    """Binned SPH velocity profile u(y)/U0 with the analytic slip profile."""
    f = _frame(dump, scene, frame)
    s = f.scene
    pr = analysis.velocity_profile(f, nbins=nbins, exclude=exclude)
    d, U0 = s["d"], s["U0"]
    yy = np.linspace(-d, d, 201)
    ua = poiseuille_slip(yy, d, s["fb"], s["nu"], Llo=s.get("Llo", 0.0),
                                  Lup=s.get("Lup", 0.0))
    fig, ax = _figure()
    ax = ax[0, 0]
    ax.plot(ua / U0, yy / d, "-", color="k", label="analytic (slip)")
    ax.plot(pr.u / U0, pr.y / d, "o", ms=4, mfc="none", label="SPH")
    ax.set_xlabel("$u/U_0$")
    ax.set_ylabel("$y/d$")
    what = "" if pr.excluded is None else f", |x - X| >= {pr.excluded[1]:g}"
    ax.set_title(f"step {f.step}: L2 error {pr.l2:.3g}{what}\n"
                 f"$L_{{up}}$ = {s.get('Lup', 0):g}, $L_{{lo}}$ = {s.get('Llo', 0):g}")
    ax.legend()
    return _save(fig, out)


def _draw_ellipse(ax, pose, s, d):
    ax.add_patch(Ellipse((pose.x / d, pose.y / d), 2 * s["a"] / d, 2 * s["b"] / d,
                         angle=math.degrees(pose.theta), fill=False, color="k", lw=1))


def _frames(dump, scene, frame, average):
    """The frame and the `average` frames up to it (1: that frame only)."""
    d = dump if isinstance(dump, analysis.Dump) else analysis.load(dump, scene)
    n = len(d)
    k = frame % n if n else 0
    if average < 1 or average > k + 1:
        raise ValueError(f"average {average}: the dump has {k + 1} frames up to frame {frame}")
    return [d[i] for i in range(k - average + 1, k + 1)]


def _window(fs):
    return f"step {fs[-1].step}" if len(fs) == 1 else \
        f"mean of {len(fs)} frames, steps {fs[0].step}-{fs[-1].step}"


def pressure_map_figure(dump, scene=None, out="pressure.png", frame=-1, nx=200, ny=None,
                        average=1):
    """Map of p / (0.5 rho0 U0^2) with the fitted ellipse outline; average
    > 1: the mean of that many frames up to `frame`, moving with the body's
    x (analysis.pressure_grid_mean)."""
    fs = _frames(dump, scene, frame, average)
    f = fs[-1]
    s = f.scene
    g = analysis.pressure_grid(f, nx=nx, ny=ny) if len(fs) == 1 else \
        analysis.pressure_grid_mean(fs, nx=nx, ny=ny)
    d = s["d"]
    fig, ax = _figure(size=(9.0, 3.2))
    ax = ax[0, 0]
    lim = np.nanmax(np.abs(g.p)) if np.isfinite(g.p).any() else 1.0
    im = ax.pcolormesh(g.x / d, g.y / d, g.p, shading="nearest", cmap="RdBu_r",
                       vmin=-lim, vmax=lim)
    if f.of_type(s.get("body_type", 4)).any():
        _draw_ellipse(ax, analysis.ellipse_pose(f), s, d)
    ax.set_aspect("equal")
    ax.set_xlabel("$x/d$")
    ax.set_ylabel("$y/d$")
    ax.set_title(f"{_window(fs)}: $p/(\\rho_0 U_0^2/2)$")
    fig.colorbar(im, ax=ax, shrink=0.8)
    return _save(fig, out)


def surface_pressure_figure(dump, scene=None, out="surface.png", frame=-1, ngamma=180, average=1):
    """Surface pressure and its y-projection against the angle gamma;
    average > 1: the mean of that many frames up to `frame` at each gamma."""
    fs = _frames(dump, scene, frame, average)
    f = fs[-1]
    sp = analysis.surface_pressure(f, ngamma=ngamma) if len(fs) == 1 else \
        analysis.surface_pressure_mean(fs, ngamma=ngamma)
    fig, ax = _figure()
    ax = ax[0, 0]
    ax.plot(sp.gamma, sp.p, "-", label="$p$")
    ax.plot(sp.gamma, sp.pny, "--", label="$p\\,n_y$")
    ax.axhline(0.0, color="0.6", lw=0.5)
    ax.set_xlim(0, 2 * math.pi)
    ax.set_xticks(np.arange(5) * math.pi / 2, ["0", "$\\pi/2$", "$\\pi$", "$3\\pi/2$", "$2\\pi$"])
    ax.set_xlabel("$\\gamma$ (from the major axis)")
    ax.set_ylabel("$p/(\\rho_0 U_0^2/2)$")
    ax.set_title(f"{_window(fs)}: X/d = {sp.pose.x / f.scene['d']:.3f}, "
                 f"Y/d = {sp.pose.y / f.scene['d']:.3f}, theta = {sp.pose.theta:.3f}")
    ax.legend()
    return _save(fig, out)


def param_value(params, name):
    """A case parameter, or the deck's default when the case did not set it
    (None if neither)."""
    if name in params:
        return params[name]
    m = re.search(rf"^variable\s+{re.escape(name)}\s+index\s+(\S+)",
                  pathlib.Path(runner.DECK).read_text(), re.M)
    return _number(m.group(1)) if m else None


def _number(s):
    """A deck default string as a number when it is one."""
    try:
        return float(s)
    except ValueError:
        return s


def _traj_source(src):
    """(traj.dat path, params dict) of a case directory or a traj file."""
    p = pathlib.Path(src)
    traj = p / "traj.dat" if p.is_dir() else p
    res = traj.parent / runner.RESULT
    params = json.loads(res.read_text()).get("params", {}) if res.is_file() else {}
    return traj, params


def trajectory_figure(sources, out="trajectory.png", label="Lup"):
    """Y/d and theta against X/d for several runs (traj.dat files or case
    directories), labelled by the parameter `label` (from each case's
    result.json, else the deck default; the file name if neither)."""
    fig, ax = _figure(2, 1, size=(7.0, 5.5), sharex=True)
    for src in sources:
        traj, params = _traj_source(src)
        c = load_traj(traj)
        v = param_value(params, label) if params else None
        name = f"{label} = {v:g}" if isinstance(v, (int, float)) else (
            f"{label} = {v}" if v is not None else f"{traj.parent.name}/{traj.name}")
        ax[0, 0].plot(c["X"], c["Y"], label=name)
        ax[1, 0].plot(c["X"], c["theta"], label=name)
    ax[0, 0].set_ylabel("$Y/d$")
    ax[1, 0].set_ylabel("$\\theta$ (rad)")
    ax[1, 0].set_xlabel("$X/d$")
    ax[0, 0].legend(fontsize="small")
    return _save(fig, out)


# the panels of period_figure: (key of period_window's dict, axis label)
PERIOD_PANELS = (("X", "$(X - X_0)/d$"), ("U", "$V_x/U_0$"), ("Y", "$Y/d$"), ("V", "$V_y/U_0$"),
                 ("cos", "$\\cos\\theta$"), ("Omega", "$\\Omega d/U_0$"),
                 ("gap", "smallest gap $/d$"), ("contact", "wall interaction"))


def period_window(case, length=None):
    """The last period of a case directory (traj.dat, result.json with its
    classification, scene.json for U0 and d), scaled as the study's period
    panels: t - t0, (X - X0)/d, V_x/U0, Y/d, V_y/U0, cos theta, Omega d/U0,
    the smallest body-wall gap / d, and the wall interaction (1 where the
    repulsion or the body-wall SPH interaction acts, else 0). The window is
    the classifier's period (for tumbling and rolling its half-turn time,
    a period of the ellipse's motion, which is symmetric under theta + pi,
    so that cos theta runs from c to -c over it),
    or `length` for a case without one (leaning, inclined; default: one
    time unit). Returns a dict of arrays and 'T' (the window), 'motion'."""
    case = pathlib.Path(case)
    for f in (runner.RESULT, "scene.json", "traj.dat"):
        if not (case / f).is_file():
            raise ValueError(f"{case}: no {f} (period panels take case directories of the runner)")
    res = json.loads((case / runner.RESULT).read_text())
    scene = json.loads((case / "scene.json").read_text())
    missing = [k for k in ("U0", "d") if k not in scene]
    if missing:
        raise ValueError(f"{case}: scene.json has no {', '.join(missing)}")
    c = load_traj(case / "traj.dat")
    if len(c) < 10 or len(c["time"]) < 2:
        raise ValueError(f"{case}: traj.dat has {len(c['time'])} rows of {len(c)} columns; "
                         "in.ellipse writes at least 10 (time X/d Y/d theta U V Omega "
                         "gap_lower gap_upper repulsion)")
    cl = res.get("classification") or {}
    T = cl.get("period") or length or 1.0
    t = c["time"]
    if T > t[-1] - t[0]:
        raise ValueError(f"{case}: the run ({t[-1] - t[0]:.4g} time units) is shorter than "
                         f"the window {T:.4g}")
    m = t >= t[-1] - T
    U0, d = scene["U0"], scene["d"]
    flag = c["repulsion"][m] != 0
    if "wall_sph" in c:
        flag = flag | (c["wall_sph"][m] != 0)
    return dict(t=t[m] - t[m][0], X=c["X"][m] - c["X"][m][0], U=c["U"][m] / U0, Y=c["Y"][m],
                V=c["V"][m] / U0, cos=np.cos(c["theta"][m]), Omega=c["Omega"][m] * d / U0,
                gap=np.minimum(c["gap_lower"][m], c["gap_upper"][m]) / d,
                contact=flag.astype(float), T=T, motion=cl.get("motion", "unknown"),
                periodic=cl.get("period") is not None, params=res.get("params", {}))


def period_figure(cases, out="period.png"):
    """One period of each case (case directories of the runner), in the
    eight panels of the study's beta 1.1 figure (period_window): one line
    per case against the time since the window's start, labelled with the
    motion type, the slip lengths and the period. A case without a period
    (leaning, inclined) shows a window as long as the longest period of the
    others."""
    windows = [period_window(p) for p in cases]
    periods = [w["T"] for w in windows if w["periodic"]]
    if periods:    # the cases without a period again, on the longest period
        windows = [w if w["periodic"] else period_window(p, max(periods))
                   for p, w in zip(cases, windows)]
    fig, ax = _figure(4, 2, size=(9.0, 9.0), sharex=True)
    for k, w in enumerate(windows):
        slip = ", ".join(f"{n} {w['params'][n]:g}" for n in ("Lup", "Llo", "Le")
                         if isinstance(w["params"].get(n), (int, float)) and w["params"][n])
        lab = f"{k + 1}: {w['motion']}" + (f" ({slip})" if slip else " (no slip)") + \
            (f", T = {w['T']:.3g}" if w["periodic"] else ", no period")
        for n, (key, ylabel) in enumerate(PERIOD_PANELS):
            a = ax[n // 2, n % 2]
            y = w[key] * 0.8 + k if key == "contact" else w[key]   # one band per case
            a.plot(w["t"], y, label=lab if n == 0 else None)
            a.set_ylabel(ylabel)
    ax[3, 1].set_yticks([k + 0.4 for k in range(len(cases))],
                        [f"{k + 1}" for k in range(len(cases))])
    ax[3, 1].set_ylabel("wall interaction (case 1, 2, ...)")
    for a in ax[3]:
        a.set_xlabel("$t - t_0$")
    ax[0, 0].legend(fontsize="x-small")
    return _save(fig, out)


def _results(sweep_dir):
    from .sweep import collect
    return collect(sweep_dir)


def _motion(res):
    m = (res.get("classification") or {}).get("motion")
    return m if m in ALL_TYPES else "unknown"


def phase_points(sweep_dir, x="Lup", y="beta", results=None):
    """{motion: [(x, y), ...]} of the cases of a sweep directory (or of its
    results, already read) whose parameters x and y are numbers
    (result.json: params, or the deck's default, and classification.motion;
    'unknown' without one)."""
    pts = {}
    for res in _results(sweep_dir) if results is None else results:
        p = res.get("params", {})
        xv, yv = param_value(p, x), param_value(p, y)
        if isinstance(xv, (int, float)) and isinstance(yv, (int, float)):
            pts.setdefault(_motion(res), []).append((xv, yv))
    return pts


def _common_params(sweep_dir, skip, results=None):
    """'Re = 10' etc.: the parameters (Re, res) that every case of a sweep
    directory (or its results, already read) has the same value of, for a
    panel's title."""
    vals = {}
    for res in _results(sweep_dir) if results is None else results:
        p = res.get("params", {})
        for k in ("Re", "res"):
            if k not in skip:
                vals.setdefault(k, set()).add(param_value(p, k))
    names = {"Re": "Re", "res": "b/dx"}
    return ", ".join(f"{names[k]} = {next(iter(v)):g}" for k, v in vals.items()
                     if len(v) == 1 and isinstance(next(iter(v)), (int, float)))


def phase_diagram_figure(sweep_dirs, x="Lup", y="beta", out="phase.png", transform=None):
    """One marker per motion type in the (x, y) parameter plane, one panel
    per sweep directory (a single directory or a list), titled with the
    parameters its cases share (Re, the level). transform: applied to each
    result first (the CLI's --reclassify)."""
    dirs = [sweep_dirs] if isinstance(sweep_dirs, (str, pathlib.Path)) else list(sweep_dirs)
    fig, axes = _figure(1, len(dirs), size=(6.0 * len(dirs), 4.0), sharey=True)
    results = [_results(d) for d in dirs]     # each directory read once
    if transform is not None:
        results = [[transform(r) for r in rs] for rs in results]
    for d, rs in zip(dirs, results):
        if not rs:
            raise ValueError(f"plot phase: no */result.json in {d}")
    for ax, d, rs in zip(axes[0], dirs, results):
        pts = phase_points(d, x, y, results=rs)
        for m in ALL_TYPES + ("unknown",):
            if m in pts:
                a = np.array(pts[m], float)
                ax.plot(a[:, 0], a[:, 1], MARKERS[m], color=COLORS[m], ms=8, mfc="none", mew=1.5,
                        ls="", label=m)
        ax.set_xlabel(x)
        common = _common_params(d, (x, y), results=rs)
        ax.set_title(f"motion types ({sum(map(len, pts.values()))} cases"
                     + (f"; {common})" if common else ")"))
        ax.margins(0.12)
        if pts:     # beside the panel: inside, it hides the corner cases
            ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axes[0, 0].set_ylabel(y)
    return _save(fig, out)


def equilibrium_figure(sweep_dir, x="Lup", out="equilibrium.png", series="beta", transform=None):
    """classification.y_eq against the parameter x, one line per value of
    the parameter `series` (None: a single series); transform as for
    phase_diagram_figure."""
    lines = {}
    for res in _results(sweep_dir):
        if transform is not None:
            res = transform(res)
        p = res.get("params", {})
        yeq = (res.get("classification") or {}).get("y_eq")
        xv = param_value(p, x)
        if yeq is None or not isinstance(xv, (int, float)):
            continue
        key = param_value(p, series) if series else None
        lines.setdefault(key, []).append((xv, yeq))
    fig, ax = _figure()
    ax = ax[0, 0]
    numeric = lambda k: isinstance(k, (int, float))
    for key in sorted(lines, key=lambda k: (not numeric(k), k if numeric(k) else str(k))):
        a = np.array(sorted(lines[key]), float)
        lab = None if key is None else f"{series} = {key:g}" if numeric(key) \
            else f"{series} = {key}"
        ax.plot(a[:, 0], a[:, 1], "o-", label=lab)
    ax.set_xlabel(x)
    ax.set_ylabel("$Y_{eq}/d$")
    if series and lines:
        ax.legend(fontsize="small")
    return _save(fig, out)
