"""sph_slip.analysis and sph_slip.plots: synthetic dumps with known fields
(exact checks), one short real run of the flagship deck, and every figure."""
import json
import math

import numpy as np
import pytest

from conftest import EXAMPLES, run_lmp
from sph_slip import analysis, cli, plots
from sph_slip.analytic import poiseuille_slip

# the flagship's channel at res 5: d = 0.7, dx = 0.05, walls 3 layers deep,
# box y in [-0.85, 0.85] (negative lower bound), a short periodic length
D, DX, NLAYER, LX = 0.7, 0.05, 3, 1.0
YLO = -D - NLAYER * DX
C, RHO0, NU, FB = 10.0, 1.0, 1.0, 4.0
LUP, LLO = 0.35, 0.07
G = 0.01                              # density gradient d rho / dy of the fluid
SCENE = dict(a=0.5, b=0.25, d=D, dx=DX, Lx=LX, rc=3 * DX, c=C, rho0=RHO0, nu=NU, fb=FB,
             U0=FB * D * D / (2 * NU), Lup=LUP, Llo=LLO, Le=0.0, fluid_type=1, body_type=4)


def lattice():
    """Lattice points (x, y) at cell centres of the box, and their types."""
    xs = (np.arange(round(LX / DX)) + 0.5) * DX
    ys = YLO + (np.arange(round(2 * (D + NLAYER * DX) / DX)) + 0.5) * DX
    X, Y = np.meshgrid(xs, ys)
    x, y = X.ravel(), Y.ravel()
    t = np.where(y < -D, 2, np.where(y > D, 3, 1))
    return x, y, t


def write_dump(path, frames, with_z=False, seed=1):
    """A LAMMPS text dump: frames = list of (step, x, y, t, vx, vy, rho);
    atoms written in a shuffled id order (the reader sorts by id)."""
    cols = "id type x y z vx vy vz c_rhoatom" if with_z else "id type x y vx vy c_rhoatom"
    rng = np.random.default_rng(seed)
    with open(path, "w") as f:
        for step, x, y, t, vx, vy, rho in frames:
            n = len(x)
            f.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{n}\n"
                    f"ITEM: BOX BOUNDS pp ff pp\n0 {LX!r}\n{YLO!r} {-YLO!r}\n"
                    f"{-DX / 2!r} {DX / 2!r}\nITEM: ATOMS {cols}\n")
            for i in rng.permutation(n):
                z = " 0" if with_z else ""
                vz = " 0" if with_z else ""
                f.write(f"{i + 1} {t[i]} {x[i]!r} {y[i]!r}{z} {vx[i]!r} {vy[i]!r}{vz} {rho[i]!r}\n")


def fields(x, y, t, scale=1.0, rho=None):
    fluid = t == 1
    vx = np.where(fluid, scale * poiseuille_slip(y, D, FB, NU, Llo=LLO, Lup=LUP), 0.0)
    if rho is None:
        rho = np.where(fluid, RHO0 + G * y, RHO0)
    return vx, np.zeros_like(x), rho


def synthetic_frames():
    x, y, t = lattice()
    return [(s, x, y, t) + fields(x, y, t, scale) for s, scale in ((0, 1.0), (100, 0.5))]


@pytest.fixture
def synthetic(tmp_path):
    """Two frames: the exact slip profile (step 0) and half of it (step 100),
    in the flagship's columns (id type x y z vx vy vz c_rhoatom, read by
    MDAnalysis' stock reader)."""
    write_dump(tmp_path / "flow.dump", synthetic_frames(), with_z=True)
    (tmp_path / "scene.json").write_text(json.dumps(SCENE))
    return tmp_path


def test_a_dump_without_z_is_refused_with_the_columns_to_write(tmp_path):
    """The deck's former 2D columns (id type x y vx vy c_rhoatom): MDAnalysis'
    reader needs x y z (and vz for the velocities); the analysis says so
    instead of reading the file through a patched reader."""
    write_dump(tmp_path / "flow.dump", synthetic_frames(), with_z=False)
    (tmp_path / "scene.json").write_text(json.dumps(SCENE))
    with pytest.raises(ValueError, match=r"no z vz columns, which MDAnalysis' LAMMPSDUMP reader "
                                         r"needs: write 'id type x y z vx vy vz c_rhoatom'"):
        analysis.load(tmp_path / "flow.dump")


def test_load_positions_not_shifted(synthetic):
    """Positions come out in box coordinates (the walls' lowest row at the
    written y = -0.825) although MDAnalysis alone shifts them to the box
    origin (0.025); float32 in MDAnalysis, hence 1e-6. The stock reader
    also gives the velocities (float32, vz = 0), the analysis the text's."""
    dump = analysis.load(synthetic / "flow.dump")
    assert len(dump) == 2 and [f.step for f in dump] == [0, 100]
    x, y, t = lattice()
    f = dump[0]
    assert np.array_equal(f.ids, np.arange(1, len(x) + 1)) and np.array_equal(f.types, t)
    walls = (f.types == 2) | (f.types == 3)
    assert f.positions[walls, 1].min() == pytest.approx(YLO + DX / 2, abs=1e-6)
    assert f.positions[walls, 1].max() == pytest.approx(-YLO - DX / 2, abs=1e-6)
    assert np.abs(f.positions - np.column_stack([x, y])).max() < 1e-6
    assert dump.universe.atoms.positions[:, 1].min() == pytest.approx(DX / 2, abs=1e-6)
    assert f.lo[1] == YLO and np.array_equal(f.density, fields(x, y, t)[2])
    md = dump.universe.trajectory[0].velocities
    assert np.abs(md[:, :2] - f.velocities).max() < 1e-6 * np.abs(f.velocities).max()
    assert not md[:, 2].any() and f.velocities.dtype == np.float64
    assert dump[-1].step == 100


def test_velocity_profile_exact(synthetic):
    """One bin per lattice row, the rows at the bin centres: the binned
    velocity is the analytic slip profile to round-off."""
    dump = analysis.load(synthetic / "flow.dump")
    pr = analysis.velocity_profile(dump[0])
    assert len(pr.y) == 28 and np.all(pr.count == round(LX / DX))
    assert pr.l2 < 1e-10
    assert np.abs(pr.u - pr.u_analytic).max() < 1e-12
    ua = poiseuille_slip(pr.y, D, FB, NU, Llo=LLO, Lup=LUP)
    assert np.array_equal(pr.u_analytic, ua) and ua[0] > 0   # slip at the lower wall
    assert analysis.velocity_profile(dump[1]).l2 == pytest.approx(0.5, abs=1e-12)
    # excluded strip |x - X| < 0.2 (periodic): 8 of the 20 columns, also across x = 0
    for X in (0.5, 0.0):
        ex = analysis.velocity_profile(dump[0], exclude=0.2, centre=X)
        assert np.all(ex.count == 12) and ex.l2 < 1e-10 and ex.excluded == (X, 0.2)
    coarse = analysis.velocity_profile(dump[0], nbins=7)   # 4 rows a bin: bin mean != centre
    assert np.all(coarse.count == 80) and 1e-5 < coarse.l2 < 1e-2


def test_pressure_grid_linear(synthetic):
    """p = c^2 (rho - rho0) with rho = rho0 + G y. The Shepard sum is a
    convex combination, so constants are exact everywhere. For a linear
    field the error is c^2 G <(y_j - y) V_j>_W / <V_j>_W: zero by symmetry
    for a symmetric neighbourhood of equal volumes; with V_j = dx^2/rho_j
    the pairs y +- s give exactly -c^2 G^2 s^2 / rho(y) each. So at interior
    grid rows on lattice rows (full support in the fluid, |y| <= d - 3h) the
    error is -c^2 G^2 M2 / rho(y), M2 the W(V+ + V-)-weighted mean of s^2
    (to O(G) relative: the kernel's second moment on the lattice, about
    0.48 h^2), and |error| <= c^2 G^2 (3h)^2 / rho_min, far below the
    first-order bound c^2 G 3h of an asymmetric neighbourhood (walls)."""
    f = analysis.load(synthetic / "flow.dump")[0]
    g = analysis.pressure_grid(f, nx=37, ny=28)              # rows on the lattice rows
    assert g.p.shape == (28, 37) and np.isfinite(g.p).all()
    scale = 0.5 * RHO0 * SCENE["U0"] ** 2
    err = g.p - (C ** 2 * G * g.y / scale)[:, None]
    interior = np.abs(g.y) <= D - 3 * DX + 1e-12
    bound = C ** 2 * G ** 2 * (3 * DX) ** 2 / (RHO0 - G * D) / scale
    assert np.abs(err[interior]).max() <= bound
    k = np.arange(-3, 4) * DX                                  # M2 at a lattice node
    sx, sy = np.meshgrid(k, k)
    w = analysis.quintic(np.hypot(sx, sy), DX)
    m2 = (w * sy ** 2).sum() / w.sum()
    expect = -C ** 2 * G ** 2 * m2 / (RHO0 + G * g.y[interior]) / scale
    assert np.allclose(err[interior], expect[:, None], rtol=0.01, atol=0)
    assert np.abs(err).max() <= C ** 2 * G * 3 * DX / scale
    # a constant density: exact everywhere, walls included
    x, y, t = lattice()
    f.density = np.full(len(x), RHO0 + 0.02)
    const = analysis.pressure_grid(f, nx=13, ny=9).p
    assert np.abs(const - C ** 2 * 0.02 / (0.5 * RHO0 * SCENE["U0"] ** 2)).max() < 1e-12
    # no fluid within 3h (deep in the wall band): NaN
    assert np.isnan(analysis.interpolate(f, [[0.5, YLO + 0.01]], analysis.pressure(f)))[0]


def test_interpolation_periodic_in_x(synthetic):
    """rho = rho0 + eps sin(k x): at grid points on lattice columns the
    x-symmetric pairs give sin(k x) sum cos(k s) W / sum W, the same factor
    for every column, also next to x = 0 and x = Lx (periodic images)."""
    f = analysis.load(synthetic / "flow.dump")[0]
    x, y, t = lattice()
    eps, k = 1e-6, 2 * math.pi / LX
    f.density = RHO0 + eps * np.sin(k * x)
    g = analysis.pressure_grid(f, nx=round(LX / DX), ny=28)
    ratio = g.p[14] * 0.5 * RHO0 * SCENE["U0"] ** 2 / (C ** 2 * eps * np.sin(k * g.x))
    assert np.ptp(ratio) < 1e-4 and 0.8 < ratio.mean() < 1.0


def band_frame(X, Y, theta, h=0.004, lx=5.0):
    """A Frame holding only an ellipse band (a = 0.5, b = 0.25, depth 0.15)
    sampled on a fine lattice, wrapped into [0, lx)."""
    a, b, rc = 0.5, 0.25, 0.15
    xs, ys = np.arange(-0.6, 0.6, h), np.arange(-0.6, 0.6, h)
    P = np.array(np.meshgrid(xs, ys)).reshape(2, -1).T
    inside = (P[:, 0] / a) ** 2 + (P[:, 1] / b) ** 2 <= 1
    core = (P[:, 0] / (a - rc)) ** 2 + (P[:, 1] / (b - rc)) ** 2 < 1
    P = P[inside & ~core]
    c, s = math.cos(theta), math.sin(theta)
    pos = np.column_stack([X + c * P[:, 0] - s * P[:, 1], Y + s * P[:, 0] + c * P[:, 1]])
    pos[:, 0] %= lx
    n = len(pos)
    scene = dict(SCENE, Lx=lx)
    return analysis.Frame(index=0, step=0, lo=np.array([0.0, YLO, -0.025]),
                          hi=np.array([lx, -YLO, 0.025]), ids=np.arange(1, n + 1),
                          types=np.full(n, 4), positions=pos, velocities=None, density=None,
                          scene=scene)


@pytest.mark.parametrize("X,Y,theta", [(0.05, -0.1, 0.6), (4.9, 0.2, -1.2), (2.0, 0.0, 0.0)])
def test_ellipse_pose_fine_band(X, Y, theta):
    """Centre (across the periodic boundary too) and angle of a finely
    sampled band to 1e-3 a; the surface points lie on the ellipse."""
    pose = analysis.ellipse_pose(band_frame(X, Y, theta))
    dx = (pose.x - X + 2.5) % 5.0 - 2.5
    assert abs(dx) < 5e-4 and abs(pose.y - Y) < 5e-4
    assert abs((pose.theta - theta + math.pi / 2) % math.pi - math.pi / 2) < 1e-3
    pts, nrm = analysis.ellipse_surface(analysis.Pose(X, Y, theta, 0), 0.5, 0.25,
                                        np.linspace(0, 2 * math.pi, 50))
    c, s = math.cos(theta), math.sin(theta)
    xb = c * (pts[:, 0] - X) + s * (pts[:, 1] - Y)
    yb = -s * (pts[:, 0] - X) + c * (pts[:, 1] - Y)
    assert np.allclose((xb / 0.5) ** 2 + (yb / 0.25) ** 2, 1.0)
    assert np.allclose(np.hypot(nrm[:, 0], nrm[:, 1]), 1.0)
    assert np.all(np.einsum("ij,ij->i", nrm, pts - [X, Y]) > 0)   # outward


@pytest.fixture(scope="module")
def flagship(tmp_path_factory):
    """The real flagship deck for 64 steps with a dump every 20 (4 frames)."""
    wd = tmp_path_factory.mktemp("flagship")
    run_lmp(EXAMPLES / "ellipse" / "in.ellipse", wd,
            {"common": EXAMPLES / "common" / "ellipse_channel.lmp", "tend": 0.04, "dump": 20})
    return wd


def test_flagship_dump(flagship, capsys):
    """Pose fitted from the body particles of the first frame against the
    deck's X0 d = 1.4, Y0 d = 0.14, theta0 = 0. X and theta to 1e-3 a (the
    lattice band is symmetric about x = 1.4); Y to 0.1 dx only: at res 5 the
    lattice sampling of the band leaves Y0 undetermined within about
    [0.1384, 0.1404] even with every particle's membership (body, fluid,
    deleted core), and the band's mean is 0.1366. Surface pressure finite at
    every gamma of every frame."""
    dump = analysis.load(flagship / "flow.dump", flagship / "scene.json")
    s = dump.scene
    assert len(dump) == 4 and dump[-1].step == 60
    a = s["a"]
    pose = analysis.ellipse_pose(dump[0])
    assert abs(pose.x - 1.4) < 1e-3 * a and abs(pose.theta) < 1e-3
    assert abs(pose.y - 0.14) < 0.1 * s["dx"]
    for f in dump:
        sp = analysis.surface_pressure(f, ngamma=90)
        assert np.isfinite(sp.p).all() and np.isfinite(sp.pny).all()
        assert sp.gamma[0] == 0 and sp.gamma[-1] < 2 * math.pi
        assert abs(sp.pose.x - 1.4) < 0.01 and abs(sp.pose.theta) < 0.01
    g = analysis.pressure_grid(dump[-1], nx=100)
    assert np.isnan(g.p).any() and np.isfinite(g.p).mean() > 0.9      # NaN inside the body
    assert np.isfinite(analysis.velocity_profile(dump[-1], exclude=0.6).l2)
    assert cli.main(["analyze", str(flagship / "flow.dump"), "--exclude", "0.6"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["step"] == 60 and out["surface_nan"] == 0 and out["exclude"][1] == 0.6
    assert out["p_min"]["value"] <= out["p_max"]["value"]


def test_frame_means_of_pressure(synthetic, flagship):
    """Two frames whose densities deviate by +e_j and -e_j from rho0 + G y:
    the pressure c^2 (rho - rho0) is linear in rho, and the interpolation
    weights V_j = m/rho_j are 1 - e_j/rho_j to first order, so the first
    order cancels in the mean and what is left is second order, at most
    (c^2 + 2 max|p|) max(e)^2 / min(rho) before the scale 0.5 rho0 U0^2,
    while one frame alone is off at first order. In the co-moving mean, a copy of a flagship frame moved by
    dX along x (periodic) and the frame itself give the frame's own grid:
    the shift samples the moved copy where the body's surroundings went
    (interpolation sees relative positions only); the surface mean of the
    two is the frame's surface pressure at every gamma. Without the shift
    (two frames of different bodies' x) the map would differ by O(1)."""
    import copy
    f0 = analysis.load(synthetic / "flow.dump")[0]
    plus, minus = copy.deepcopy(f0), copy.deepcopy(f0)
    e = 0.003 * np.sin(np.arange(len(f0.density)))
    plus.density, minus.density = f0.density + e, f0.density - e
    ref = analysis.pressure_grid(f0, nx=37, ny=28).p
    mean = analysis.pressure_grid_mean([plus, minus], nx=37, ny=28).p
    scale = 0.5 * RHO0 * SCENE["U0"] ** 2
    pmax = np.abs(ref).max() * scale
    second = (C ** 2 + 2 * pmax) * np.abs(e).max() ** 2 / (f0.density - np.abs(e)).min() / scale
    assert np.isfinite(ref).all() and np.abs(mean - ref).max() <= second
    assert np.abs(analysis.pressure_grid(plus, nx=37, ny=28).p - ref).max() > 10 * second

    f = analysis.load(flagship / "flow.dump", flagship / "scene.json")[-1]
    moved = copy.deepcopy(f)
    dX = 0.37 * f.Lx
    moved.positions = moved.positions.copy()
    moved.positions[:, 0] = f.lo[0] + np.mod(moved.positions[:, 0] + dX - f.lo[0], f.Lx)
    g = analysis.pressure_grid(f, nx=80)
    gm = analysis.pressure_grid_mean([moved, f], nx=80)
    fin = np.isfinite(g.p)
    assert np.array_equal(fin, np.isfinite(gm.p))
    pscale = np.nanmax(np.abs(g.p))
    assert np.abs(gm.p[fin] - g.p[fin]).max() <= 1e-9 * pscale
    unshifted = np.nanmean([analysis.pressure_grid(moved, nx=80).p, g.p], axis=0)
    assert np.nanmax(np.abs(unshifted - g.p)) > 0.1 * pscale
    sp = analysis.surface_pressure(f, ngamma=90)
    spm = analysis.surface_pressure_mean([moved, f], ngamma=90)
    assert np.abs(spm.p - sp.p).max() <= 1e-9 * np.abs(sp.p).max()
    # the figures and the CLI take the mean; more frames than the dump has is an error
    assert cli.main(["plot", "pressure", str(flagship / "flow.dump"), "--average", "4",
                     "--nx", "60", "-o", str(synthetic / "pm.png")]) == 0
    assert is_png(synthetic / "pm.png")
    assert cli.main(["plot", "surface", str(flagship / "flow.dump"), "--average", "3",
                     "-o", str(synthetic / "sm.png")]) == 0
    assert is_png(synthetic / "sm.png")
    with pytest.raises(ValueError, match="average 5: the dump has 4 frames"):
        plots.pressure_map_figure(flagship / "flow.dump", None, synthetic / "x.png", average=5)


# ---------------------------------------------------------------- figures

def traj_lines(kind):
    t = np.linspace(0, 2, 21)
    X = 2 + 0.5 * t
    Y = 0.2 * np.exp(-t) if kind == "settle" else 0.3 + 0 * t
    th = 0.1 * np.sin(3 * t) if kind == "settle" else math.pi * t
    cols = [t, X, Y, th, 0 * t + 0.5, 0 * t, 0 * t, 0.5 + 0 * t, 0.3 + 0 * t, 0 * t]
    if kind == "settle":
        cols.append(0 * t)          # the newer wall_sph column
    return "# time X/d Y/d theta U V Omega gap_lower gap_upper repulsion wall_sph\n" + \
        "\n".join(" ".join(f"{c[i]:.6g}" for c in cols) for i in range(len(t))) + "\n"


@pytest.fixture
def sweep_dir(tmp_path):
    """A fake sweep: case directories with result.json (and traj.dat)."""
    cases = [({"beta": 1.4, "Lup": 0.0}, "lying", 0.0), ({"beta": 1.4, "Lup": 0.5}, "inclined", 0.21),
             ({"beta": 2.0, "Lup": 0.0}, "tumbling", 0.3), ({"beta": 2.0, "Lup": 0.5}, "rolling", 0.5),
             ({"Lup": 1.0}, "leaning", 0.6),               # beta: the deck default 1.4
             ({"beta": 2.0, "Lup": 1.0}, None, None)]      # unknown motion, no y_eq
    root = tmp_path / "runs"
    for i, (p, motion, yeq) in enumerate(cases):
        d = root / f"case{i}"
        d.mkdir(parents=True)
        d.joinpath("result.json").write_text(json.dumps(
            {"params": p, "status": "done", "classification": {"motion": motion, "y_eq": yeq}}))
        d.joinpath("traj.dat").write_text(traj_lines("settle" if i % 2 else "tumble"))
    return root


def is_png(path):
    with open(path, "rb") as f:
        return f.read(8) == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 1000


def test_dump_figures(flagship, tmp_path):
    dump = analysis.load(flagship / "flow.dump")
    outs = [plots.profile_figure(dump, None, tmp_path / "profile.png", exclude=0.6),
            plots.pressure_map_figure(flagship / "flow.dump", flagship / "scene.json",
                                      tmp_path / "pressure.png", nx=80),
            plots.surface_pressure_figure(dump, None, tmp_path / "surface.png", frame=0)]
    assert all(is_png(o) for o in outs)


def test_run_and_sweep_figures(sweep_dir, flagship, tmp_path):
    srcs = [sweep_dir / "case0", sweep_dir / "case1" / "traj.dat", flagship / "traj.dat"]
    outs = [plots.trajectory_figure(srcs, tmp_path / "traj.png", label="Lup"),
            plots.phase_diagram_figure(sweep_dir, x="Lup", y="beta", out=tmp_path / "phase.png"),
            plots.equilibrium_figure(sweep_dir, x="Lup", out=tmp_path / "eq.png"),
            plots.equilibrium_figure(sweep_dir, x="beta", out=tmp_path / "eq1.png", series=None)]
    assert all(is_png(o) for o in outs)
    assert plots.param_value({"Lup": 0.5}, "beta") == 1.4     # deck default


@pytest.mark.parametrize("kind", ["profile", "pressure", "surface", "trajectory", "phase",
                                  "equilibrium"])
def test_plot_cli(kind, flagship, sweep_dir, tmp_path, capsys):
    inputs = {"profile": [str(flagship / "flow.dump")], "pressure": [str(flagship / "flow.dump")],
              "surface": [str(flagship / "flow.dump")],
              "trajectory": [str(sweep_dir / "case0"), str(sweep_dir / "case3")],
              "phase": [str(sweep_dir)], "equilibrium": [str(sweep_dir)]}[kind]
    out = tmp_path / f"{kind}.png"
    extra = {"pressure": ["--nx", "60"], "trajectory": ["--label", "beta"],
             "phase": ["--x", "Lup", "--y", "beta"], "equilibrium": ["--x", "Lup"]}.get(kind, [])
    assert cli.main(["plot", kind, *inputs, "-o", str(out), *extra]) == 0
    assert is_png(out) and capsys.readouterr().out.strip() == str(out)


def period_case(root, name, period, motion="lying", T_run=10.0, wall_sph=True):
    """A case directory with a synthetic traj.dat (samples every 0.01: Y/d =
    0.1 cos, U = 5, V = 0.1 sin, Omega = 2, gaps 0.3 + 0.1 t / 0.2, the
    repulsion on for 9.0 <= t < 9.2, wall_sph (the 11th column, or none)
    on for t >= 9.5), its result.json (classification with `period`) and
    scene.json (U0 = 10, d = 0.5)."""
    d = root / name
    d.mkdir(parents=True)
    t = np.arange(0, T_run + 1e-9, 0.01)
    cols = [t, 2 + 10 * t, 0.1 * np.cos(t), 0.3 * t, 5 + 0 * t, 0.1 * np.sin(t), 2 + 0 * t,
            0.3 + 0.1 * t, 0.2 + 0 * t, ((t >= 9.0 - 1e-9) & (t < 9.2 - 1e-9)).astype(float)]
    if wall_sph:
        cols.append((t >= 9.5 - 1e-9).astype(float))
    d.joinpath("traj.dat").write_text(
        "# time X/d Y/d theta U V Omega gap_lower gap_upper repulsion wall_sph\n" +
        "\n".join(" ".join(f"{c[i]:.10g}" for c in cols) for i in range(len(t))) + "\n")
    d.joinpath("result.json").write_text(json.dumps(
        {"params": {"Lup": 0.4}, "classification": {"motion": motion, "period": period}}))
    d.joinpath("scene.json").write_text(json.dumps({"U0": 10.0, "d": 0.5}))
    return d


def test_period_window_scales_the_last_period(tmp_path):
    """period_window: the last period of the run (here 2 of 10 time units),
    t from 0, X from 0, V/U0, Omega d/U0, the smaller gap / d, the wall
    interaction where wall_sph is set; a case without a period takes the
    length given; a window longer than the run and a directory without
    result.json are refused with the reason."""
    w = plots.period_window(period_case(tmp_path, "p", 2.0))
    assert w["T"] == 2.0 and w["periodic"] and w["motion"] == "lying"
    assert w["t"][0] == 0.0 and w["t"][-1] == pytest.approx(2.0, abs=1e-9)
    assert w["X"][0] == 0.0 and w["X"][-1] == pytest.approx(20.0, rel=1e-9)
    assert np.allclose(w["U"], 0.5) and np.allclose(w["Omega"], 2 * 0.5 / 10.0)
    assert np.allclose(w["Y"], 0.1 * np.cos(8.0 + w["t"]))       # Y/d as traj.dat has it
    assert np.allclose(w["V"], 0.1 * np.sin(8.0 + w["t"]) / 10.0)
    assert np.allclose(w["cos"], np.cos(0.3 * (8.0 + w["t"])))
    assert np.allclose(w["gap"], 0.2 / 0.5)          # the upper gap is the smaller one
    rep = (w["t"] >= 1.0 - 1e-6) & (w["t"] < 1.2 - 1e-6)
    assert np.array_equal(w["contact"], (rep | (w["t"] >= 1.5 - 1e-6)).astype(float))
    # a traj.dat without the wall_sph column: the repulsion alone
    w = plots.period_window(period_case(tmp_path, "old", 2.0, wall_sph=False))
    assert np.array_equal(w["contact"], rep.astype(float))
    w = plots.period_window(period_case(tmp_path, "lean", None, motion="leaning"), length=3.0)
    assert w["T"] == 3.0 and not w["periodic"] and w["t"][-1] == pytest.approx(3.0, abs=1e-9)
    with pytest.raises(ValueError, match="shorter than the window 12"):
        plots.period_window(period_case(tmp_path, "long", 12.0))
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no result.json"):
        plots.period_window(tmp_path / "empty")
    bad = period_case(tmp_path, "noU0", 2.0)
    (bad / "scene.json").write_text(json.dumps({"d": 0.5}))
    with pytest.raises(ValueError, match="scene.json has no U0"):
        plots.period_window(bad)
    bad = period_case(tmp_path, "short", 2.0)
    (bad / "traj.dat").write_text("# time X/d\n0 1\n1 2\n")
    with pytest.raises(ValueError, match="in.ellipse writes at least 10"):
        plots.period_window(bad)


def test_period_figure_cli(tmp_path, capsys):
    """plot period: one PNG of a periodic and a non-periodic case (the
    latter on the other's period); a bad input is a message, not a
    traceback."""
    cases = [period_case(tmp_path, "a", 2.0), period_case(tmp_path, "b", None, motion="leaning")]
    out = tmp_path / "period.png"
    assert cli.main(["plot", "period", *map(str, cases), "-o", str(out)]) == 0
    assert is_png(out) and capsys.readouterr().out.strip() == str(out)
    (tmp_path / "empty").mkdir()
    assert cli.main(["plot", "period", str(tmp_path / "empty"), "-o", str(out)]) != 0
    assert "no result.json" in capsys.readouterr().err


def test_ellipse_distance_against_exact_and_sampled_distances():
    """sph_slip.locate.ellipse_distance: exact on the axes outside (the
    excess over a or b), -b at the centre and b - |v| on the minor axis
    inside, zero on the boundary, and within 1e-9 of the distance to 200 000
    boundary points elsewhere (these 40 points: the sampling's own error is
    below 1e-9 for them, growing as the square of its spacing over the
    distance near the boundary)."""
    from sph_slip.locate import ellipse_distance
    a, b = 0.5, 0.25
    for d in (0.0, 0.013, 0.2):
        assert ellipse_distance(a + d, 0.0, a, b) == pytest.approx(d, abs=1e-12)
        assert ellipse_distance(0.0, -(b + d), a, b) == pytest.approx(d, abs=1e-12)
    assert ellipse_distance(0.0, 0.0, a, b) == pytest.approx(-b, abs=1e-12)
    assert ellipse_distance(0.0, 0.1, a, b) == pytest.approx(-(b - 0.1), abs=1e-12)
    phi = np.linspace(0.0, 2 * np.pi, 200_000, endpoint=False)
    rng = np.random.default_rng(3)
    for u, v in rng.uniform(-0.8, 0.8, size=(40, 2)):
        ref = np.min(np.hypot(u - a * np.cos(phi), v - b * np.sin(phi)))
        ref = -ref if (u / a) ** 2 + (v / b) ** 2 < 1 else ref
        assert ellipse_distance(u, v, a, b) == pytest.approx(ref, abs=1e-9), (u, v)
    assert ellipse_distance(a * math.cos(1.0), b * math.sin(1.0), a, b) == pytest.approx(0.0, abs=1e-12)


def test_locate_classes_rotation_and_periodic_wrap():
    """sph_slip.locate.locate: a standing body (theta = pi/2) half a spacing
    from the upper wall: an atom between it and the wall is in the gap, one
    beside it at the centreline at the body, one on the lower wall far away
    at the wall, one mid-way across the channel far away in the bulk; the
    distance is taken across the periodic boundary in x."""
    from sph_slip.locate import locate
    scene = dict(a=0.5, b=0.25, d=0.55, dx=0.05, Lx=5.0)
    body = (0.05, 0.0, math.pi / 2)          # centre near x = 0; top at y = 0.5
    gap = locate(0.05, 0.525, body, scene)
    assert gap["where"] == "gap"
    assert gap["body_dx"] == pytest.approx(0.5, abs=1e-9) and gap["wall_dx"] == pytest.approx(0.5, abs=1e-9)
    # beside the body, across x = 0 (Lx = 5): 1 dx left of its side at x = 0.05 - b
    side = locate(5.0 + 0.05 - 0.25 - 0.05, 0.0, body, scene)
    assert side["where"] == "body" and side["body_dx"] == pytest.approx(1.0, abs=1e-9)
    wall = locate(2.5, -0.53, body, scene)
    assert wall["where"] == "wall" and wall["wall_dx"] == pytest.approx(0.4, abs=1e-9)
    bulk = locate(2.5, 0.0, body, scene)
    assert bulk["where"] == "bulk" and bulk["body_dx"] > 30
    # the sense of theta (counter-clockwise from +x, as fix rigid/ellipse):
    # at theta = pi/4, half a spacing beyond the tip of the major axis and
    # one spacing beyond the minor axis' end; with the body at -pi/4 the tip
    # point lies on its minor axis, 0.525 - b = 5.5 spacings out
    X, Y, th = 2.5, 0.0, math.pi / 4
    c, s = math.cos(th), math.sin(th)
    tip = (X + (0.5 + 0.025) * c, Y + (0.5 + 0.025) * s)
    side = (X - (0.25 + 0.05) * s, Y + (0.25 + 0.05) * c)
    assert locate(*tip, (X, Y, th), scene)["body_dx"] == pytest.approx(0.5, abs=1e-9)
    assert locate(*side, (X, Y, th), scene)["body_dx"] == pytest.approx(1.0, abs=1e-9)
    assert locate(*tip, (X, Y, -th), scene)["body_dx"] == pytest.approx(5.5, abs=1e-9)


def test_phase_points_and_one_panel_per_sweep(sweep_dir, tmp_path, capsys):
    """plots.phase_points: every case with numeric parameters at its (x, y),
    under its motion ('unknown' without one; beta from the deck's default
    where a case does not set it). plot phase with two sweep directories
    draws two panels side by side: a PNG twice as wide as with one."""
    pts = plots.phase_points(sweep_dir, x="Lup", y="beta")
    assert {m: sorted(v) for m, v in pts.items()} == {
        "lying": [(0.0, 1.4)], "inclined": [(0.5, 1.4)], "tumbling": [(0.0, 2.0)],
        "rolling": [(0.5, 2.0)], "leaning": [(1.0, 1.4)], "unknown": [(1.0, 2.0)]}

    def width(png):
        with open(png, "rb") as f:
            return int.from_bytes(f.read(24)[16:20], "big")
    one, two = tmp_path / "one.png", tmp_path / "two.png"
    assert cli.main(["plot", "phase", str(sweep_dir), "-o", str(one)]) == 0
    assert cli.main(["plot", "phase", str(sweep_dir), str(sweep_dir), "-o", str(two)]) == 0
    assert is_png(one) and is_png(two) and width(two) == 2 * width(one)
    # a panel's title names what its cases share (here the deck's defaults)
    assert plots._common_params(sweep_dir, ("Lup", "beta")) == "Re = 1, b/dx = 5"
    # a directory without results is an error, not an empty panel
    (tmp_path / "empty").mkdir()
    assert cli.main(["plot", "phase", str(sweep_dir), str(tmp_path / "empty"), "-o", str(two)]) != 0
    assert "no */result.json in" in capsys.readouterr().err
