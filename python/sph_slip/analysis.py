"""Post-processing of the flagship deck's particle dumps with MDAnalysis.

examples/ellipse/in.ellipse run with ``-var dump N`` writes ``flow.dump``
(columns ``id type x y z vx vy vz c_rhoatom``, 2D, walls at y = -d, +d, periodic
in x) and always ``scene.json`` (a, b, d, dx, Lx, rc, c, rho0, nu, fb, U0,
slip lengths Lup, Llo, Le in absolute length units, fluid_type, body_type).
A run through sph_slip.runner adds the pair style's ``kernel``, ``h`` and
``chi`` (read from the pair_style command in log.lammps); the analysis uses
them (:func:`kernel_settings`).

Reading (:func:`load`): MDAnalysis' ``LAMMPSDUMP`` reader (``DumpReader``)
provides the frames, the topology (ids, types) and the positions, as it
is: the dump has the columns that reader needs, ``x y z`` (and ``vx vy vz``
for velocities; z and vz are zero in 2D), which the deck writes. A dump
without ``z`` (written by the deck before 17 Dec 2026, ``id type x y vx vy
c_rhoatom``) is refused with a message: rerun the case, or add the
columns. The reader translates the box to the origin (positions relative
to the lower box corner, MDAnalysis >= 2.4) and keeps them in float32: the
lower bounds, read here from each frame's ``ITEM: BOX BOUNDS``, are added
back and the result is checked against the frame's text columns (to 1e-5
of the box length). Should a version not shift, its positions match
unchanged and are used as they are; any other mismatch is an error.

The density (``c_rhoatom``) is a column MDAnalysis 2.4.2 (Debian 12's)
cannot deliver: its DumpReader reads coordinates, image flags, velocities
and forces only and has no keyword for further per-atom columns. It is
therefore read from the same frame of the dump text with numpy
(:func:`read_text_frame`, sorted by id like MDAnalysis' atoms), as are the
velocities (float64, not MDAnalysis' float32). This is the one
workaround left; it uses no private part of MDAnalysis.

Analysis (frames from :func:`load`):

* :func:`velocity_profile`: binned fluid x-velocity across the channel
  against :func:`sph_slip.analytic.poiseuille_slip` for the scene;
* :func:`pressure_grid`: p = c^2 (rho - rho0) + chi on a uniform grid (chi
  the scene's);
* :func:`ellipse_pose`: centre and angle of the ellipse from its particles;
* :func:`surface_pressure`: p just outside the ellipse against the angle
  gamma from the major axis.

Interpolation (:func:`interpolate`): Shepard-normalised SPH sum over the
fluid particles, f(r) = sum_j f_j V_j W(|r - r_j|) / sum_j V_j W, with the
kernel and smoothing length h of the run (scene.json's ``kernel`` and ``h``:
quintic, support 3h, or Wendland C2 / C4, support 2h, as in
src/SPH_SLIP/sph_kernel.h), V_j = m / rho_j with m = dx^2 (2D, the deck's
``mass * dx^2``), periodic in x; NaN where no fluid particle is within the
support. A scene.json without ``kernel`` (written by the deck alone, or
before the runner recorded it) is taken as the deck's default, the quintic
with h = dx, and chi = 0, with a warning; a kernel the analysis does not
implement, or a scene whose rc contradicts the assumption, is an error.
Pressures are normalised by 0.5 rho0 U0^2.
"""
from dataclasses import dataclass
import importlib
import json
import math
import pathlib
import warnings

import numpy as np
from scipy.spatial import cKDTree

from . import kernels
from .analytic import poiseuille_slip
from .kernels import quintic, wendland_c2, wendland_c4  # noqa: F401  (analysis.quintic, ...)

DENSITY_COLUMNS = ("c_rhoatom", "rho", "c_rho", "density")


# ---------------------------------------------------------------- reading

def _missing_xyz(cols):
    """The columns MDAnalysis' LAMMPSDUMP reader needs that a dump's ATOMS
    line lacks: x y z, and vz when vx, vy are there but vz is not (the
    reader would then drop the velocities)."""
    need = ["x", "y", "z"] + (["vz"] if "vx" in cols and "vy" in cols else [])
    return [c for c in need if c not in cols]


def _frame_offsets(path):
    """Byte offsets of the ``ITEM: TIMESTEP`` lines of a dump."""
    offsets, pos = [], 0
    with open(path, "rb") as f:
        for line in f:
            if line.startswith(b"ITEM: TIMESTEP"):
                offsets.append(pos)
            pos += len(line)
    return offsets


def read_text_frame(path, offset):
    """One frame of a dump read with numpy from byte `offset`: dict with
    step, lo, hi (box bounds, length 3), columns (names) and data (float64,
    rows sorted by id)."""
    with open(path, "rb") as f:
        f.seek(offset)
        head = [f.readline().decode() for _ in range(9)]
        if not head[0].startswith("ITEM: TIMESTEP") or not head[4].startswith("ITEM: BOX BOUNDS"):
            raise ValueError(f"{path}: no dump frame at byte {offset}")
        if "xy" in head[4].split():
            raise ValueError(f"{path}: triclinic boxes are not supported")
        n = int(head[3])
        bounds = np.array([[float(v) for v in head[k].split()[:2]] for k in (5, 6, 7)])
        cols = head[8].split()[2:]
        lines = [f.readline() for _ in range(n)]
    data = np.array(b"".join(lines).split(), dtype=float).reshape(n, len(cols))
    data = data[np.argsort(data[:, cols.index("id")], kind="stable")]
    return dict(step=int(head[1]), lo=bounds[:, 0], hi=bounds[:, 1], columns=cols, data=data)


def _universe(path):
    """MDAnalysis Universe of a dump (stock LAMMPSDUMP reader); ValueError
    naming the missing columns when the dump lacks ones the reader needs."""
    with open(path) as f:
        head = [f.readline() for _ in range(9)]
    if not head[8].startswith("ITEM: ATOMS"):
        raise ValueError(f"{path}: not a LAMMPS text dump (no ITEM: ATOMS line)")
    missing = _missing_xyz(head[8].split()[2:])
    if missing:
        raise ValueError(f"{path}: the dump has no {' '.join(missing)} column"
                         f"{'s' if len(missing) > 1 else ''}, which MDAnalysis' LAMMPSDUMP reader "
                         "needs: write 'id type x y z vx vy vz c_rhoatom' (as "
                         "examples/ellipse/in.ellipse does) and rerun the case")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")      # "Guessed all Masses to 1.0"
        # MDAnalysis' import installs its own DeprecationWarning filter, which
        # would show the xdrlib deprecation: import that module quietly first
        try:
            importlib.import_module("xdrlib")
        except ImportError:
            pass
        import MDAnalysis as mda
        return mda.Universe(str(path), format="LAMMPSDUMP")


@dataclass
class Frame:
    """One dump frame; positions in true box coordinates (x, y)."""
    index: int
    step: int
    lo: np.ndarray              # lower box bounds (x, y, z)
    hi: np.ndarray
    ids: np.ndarray
    types: np.ndarray           # int
    positions: np.ndarray       # (N, 2): MDAnalysis' positions + lower bounds
    velocities: np.ndarray      # (N, 2) float64 from the text, or None
    density: np.ndarray         # (N,) from the text, or None
    scene: dict

    @property
    def Lx(self):
        return float(self.hi[0] - self.lo[0])

    def of_type(self, t):
        """Boolean mask of the particles of type t."""
        return self.types == t


class Dump:
    """Frames of a dump: ``len(dump)``, ``dump[i]`` (negative i allowed),
    iteration. ``universe`` is the MDAnalysis Universe behind them."""

    def __init__(self, path, scene):
        self.path = pathlib.Path(path)
        self.scene = scene
        self.universe = _universe(self.path)
        self._offsets = _frame_offsets(self.path)
        if len(self._offsets) != self.universe.trajectory.n_frames:
            raise ValueError(f"{path}: {len(self._offsets)} frames in the text, "
                             f"{self.universe.trajectory.n_frames} for MDAnalysis")
        self.types = self.universe.atoms.types.astype(int)
        self.ids = self.universe.atoms.ids.astype(int)

    def __len__(self):
        return len(self._offsets)

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    def __getitem__(self, i):
        n = len(self)
        if not -n <= i < n:
            raise IndexError(f"frame {i} of {n}")
        i %= n
        ts = self.universe.trajectory[i]
        txt = read_text_frame(self.path, self._offsets[i])
        cols, data = txt["columns"], txt["data"]
        if ts.data.get("step", txt["step"]) != txt["step"] or \
                not np.array_equal(data[:, cols.index("id")].astype(int), self.ids):
            raise ValueError(f"{self.path}: frame {i}: MDAnalysis and the text disagree")
        pos = _true_positions(ts.positions[:, :2], txt["lo"][:2],
                              data[:, [cols.index("x"), cols.index("y")]],
                              txt["hi"][:2] - txt["lo"][:2])
        vel = data[:, [cols.index("vx"), cols.index("vy")]] if {"vx", "vy"} <= set(cols) else None
        rcol = next((c for c in DENSITY_COLUMNS if c in cols), None)
        rho = data[:, cols.index(rcol)] if rcol else None
        return Frame(index=i, step=txt["step"], lo=txt["lo"], hi=txt["hi"], ids=self.ids,
                     types=self.types, positions=pos, velocities=vel, density=rho,
                     scene=self.scene)


def _true_positions(md, lo, text, length):
    """MDAnalysis positions (shifted to the box origin, float32) with the
    lower box bounds added back; checked against the text columns."""
    tol = 1e-5 * max(1.0, float(np.max(np.abs(length))))
    for shift in (lo, np.zeros_like(lo)):   # MDAnalysis >= 2.4 shifts; older does not
        pos = md.astype(float) + shift
        if np.max(np.abs(pos - text), initial=0.0) <= tol:
            return pos
    raise ValueError("MDAnalysis positions do not match the dump text")


def load(dump, scene_json=None):
    """Open a dump: returns a :class:`Dump`. scene_json defaults to
    scene.json next to the dump."""
    dump = pathlib.Path(dump)
    scene_json = pathlib.Path(scene_json) if scene_json else dump.parent / "scene.json"
    scene = json.loads(scene_json.read_text())
    return Dump(dump, scene)


def as_frame(dump, frame=-1, scene=None):
    """A Frame from a Frame, a Dump or a dump path (frame index `frame`)."""
    if isinstance(dump, Frame):
        return dump
    if not isinstance(dump, Dump):
        dump = load(dump, scene)
    return dump[frame]


# ---------------------------------------------------------------- kernel

# the kernel values are those of sph_slip.kernels (one place for the package)
# name (as pair sph/tvf's kernel keyword) -> (W(r, h), support radius / h)
KERNELS = {name: (k[0], k[2]) for name, k in kernels.KERNELS.items()}


@dataclass
class KernelSettings:
    name: str
    h: float
    support: float           # support radius / h
    chi: float
    assumed: tuple = ()      # the keys scene.json lacked and that were assumed

    def W(self, r):
        return KERNELS[self.name][0](r, self.h)

    @property
    def radius(self):
        return self.support * self.h


def kernel_settings(scene, warn=True):
    """The kernel, h and chi of the run a scene.json describes.

    ``kernel`` present: one of :data:`KERNELS` (else ValueError); h is
    scene["h"], or rc / support; when both are given they must agree.
    ``kernel`` absent: the deck's default is assumed, the quintic with
    h = dx (an error when the scene's rc is not 3 dx, which contradicts
    it). ``chi`` absent: 0 is assumed. Assumptions are listed in
    ``assumed`` and, with warn, reported by a warning."""
    assumed = []
    name = scene.get("kernel")
    if name is None:
        name, assumed = "quintic", ["kernel (quintic, h = dx)"]
        h = float(scene["dx"])
        if "rc" in scene and not math.isclose(float(scene["rc"]), 3.0 * h, rel_tol=1e-9):
            raise ValueError(f"scene.json records no kernel, and its rc = {scene['rc']!r} is not "
                             f"3 dx (= {3.0 * h!r}) as the assumed quintic with h = dx needs: "
                             "add kernel and h to scene.json (the run's pair_style sph/tvf)")
    else:
        if name not in KERNELS:
            raise ValueError(f"scene.json: kernel {name!r} is not one the analysis implements "
                             f"({', '.join(KERNELS)})")
        support = KERNELS[name][1]
        if "h" in scene:
            h = float(scene["h"])
            if "rc" in scene and not math.isclose(float(scene["rc"]), support * h, rel_tol=1e-9):
                raise ValueError(f"scene.json: rc = {scene['rc']!r} is not {support:g} h "
                                 f"(h = {h!r}) as kernel {name} has it")
        elif "rc" in scene:
            h = float(scene["rc"]) / support
        else:
            raise ValueError(f"scene.json: kernel {name} without h or rc: the smoothing length "
                             "is unknown")
    if not h > 0:
        raise ValueError(f"scene.json: smoothing length h = {h!r} must be positive")
    chi = scene.get("chi")
    if chi is None:
        chi = 0.0
        assumed.append("chi (0)")
    chi = float(chi)
    if not math.isfinite(chi):
        raise ValueError(f"scene.json: chi = {scene['chi']!r} is not a finite number")
    if assumed and warn:
        warnings.warn(f"scene.json records no {' and no '.join(a.split(' ', 1)[0] for a in assumed)}: "
                      f"assuming {', '.join(assumed)}, the deck's defaults", stacklevel=3)
    return KernelSettings(name=name, h=h, support=KERNELS[name][1], chi=chi,
                          assumed=tuple(assumed))


def pressure(frame, chi=None):
    """Per-particle EOS pressure c^2 (rho - rho0) + chi (chi: the scene's,
    see :func:`kernel_settings`, unless given)."""
    s = frame.scene
    if chi is None:
        chi = kernel_settings(s).chi
    return s["c"] ** 2 * (frame.density - s.get("rho0", 1.0)) + chi


def _p_scale(scene):
    return 0.5 * scene.get("rho0", 1.0) * scene["U0"] ** 2


def interpolate(frame, points, values, h=None):
    """Shepard-normalised SPH interpolation of per-particle `values` (all
    particles; only the fluid ones are used) at `points` (M, 2): the module
    docstring's sum with the scene's kernel (:func:`kernel_settings`; h, if
    given, replaces its smoothing length), periodic in x. NaN where no fluid
    particle is within the kernel's support."""
    if frame.density is None:
        raise ValueError("the dump has no density column (c_rhoatom)")
    s = frame.scene
    ks = kernel_settings(s)
    kern = KERNELS[ks.name][0]
    h = ks.h if h is None else h
    radius = ks.support * h
    fluid = frame.of_type(s.get("fluid_type", 1))
    xy = frame.positions[fluid]
    f = np.asarray(values, float)[fluid]
    vol = s["dx"] ** 2 / frame.density[fluid]
    x0, L = frame.lo[0], frame.Lx
    # periodic images of the particles within the support of the x ends
    lo_img = xy[:, 0] < x0 + radius
    hi_img = xy[:, 0] >= x0 + L - radius
    xy = np.vstack([xy, xy[lo_img] + [L, 0.0], xy[hi_img] - [L, 0.0]])
    f = np.concatenate([f, f[lo_img], f[hi_img]])
    vol = np.concatenate([vol, vol[lo_img], vol[hi_img]])
    pts = np.array(points, float).reshape(-1, 2)
    pts[:, 0] = x0 + np.mod(pts[:, 0] - x0, L)
    pairs = cKDTree(pts).sparse_distance_matrix(cKDTree(xy), radius, output_type="ndarray")
    i, j = pairs["i"], pairs["j"]
    w = vol[j] * kern(pairs["v"], h)
    num = np.bincount(i, w * f[j], minlength=len(pts))
    den = np.bincount(i, w, minlength=len(pts))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / den, np.nan)


# ---------------------------------------------------------------- ellipse

@dataclass
class Pose:
    x: float
    y: float
    theta: float       # major axis angle from +x, in (-pi/2, pi/2]
    n: int             # number of body particles


def ellipse_pose(frame):
    """Centre and orientation of the ellipse from its particles (body_type):
    x by the circular mean (periodic direction) then the mean of the
    unwrapped x, y by the mean, theta from the second-moment tensor (the
    eigenvector of the larger eigenvalue is the major axis a). The particles
    are a lattice-sampled band, so the centre carries a sampling error of up
    to about 0.1 dx (0.007 a at the deck's res 5; less when the centre sits
    on a lattice symmetry point)."""
    s = frame.scene
    m = frame.of_type(s.get("body_type", 4))
    if not m.any():
        raise ValueError("no body particles in the frame")
    x, y = frame.positions[m, 0], frame.positions[m, 1]
    x0, L = frame.lo[0], frame.Lx
    phi = 2 * math.pi * (x - x0) / L
    xc = x0 + L / (2 * math.pi) * math.atan2(np.mean(np.sin(phi)), np.mean(np.cos(phi)))
    xu = xc + np.mod(x - xc + L / 2, L) - L / 2          # unwrapped about xc
    X, Y = float(np.mean(xu)), float(np.mean(y))
    dx_, dy_ = xu - X, y - Y
    sxx, syy, sxy = np.mean(dx_ * dx_), np.mean(dy_ * dy_), np.mean(dx_ * dy_)
    th = 0.5 * math.atan2(2 * sxy, sxx - syy)
    if th <= -math.pi / 2 + 1e-15:
        th += math.pi
    return Pose(x=x0 + (X - x0) % L, y=Y, theta=th, n=int(m.sum()))


def ellipse_surface(pose, a, b, gamma):
    """Surface points (M, 2) and outward unit normals (M, 2) at the polar
    angles gamma measured from the major axis (body frame, counter-clockwise)."""
    g = np.asarray(gamma, float)
    r = a * b / np.sqrt((b * np.cos(g)) ** 2 + (a * np.sin(g)) ** 2)
    xb, yb = r * np.cos(g), r * np.sin(g)
    nxb, nyb = xb / a ** 2, yb / b ** 2
    nn = np.hypot(nxb, nyb)
    nxb, nyb = nxb / nn, nyb / nn
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    pts = np.column_stack([pose.x + c * xb - s * yb, pose.y + s * xb + c * yb])
    nrm = np.column_stack([c * nxb - s * nyb, s * nxb + c * nyb])
    return pts, nrm


# ---------------------------------------------------------------- analyses

@dataclass
class Profile:
    y: np.ndarray            # bin centres
    u: np.ndarray            # mean fluid vx per bin (NaN if empty)
    u_analytic: np.ndarray   # poiseuille_slip at the bin centres
    count: np.ndarray
    l2: float                # ||u - u_a|| / ||u_a|| over the non-empty bins
    excluded: tuple = None   # (X, w) of the excluded strip, or None


def velocity_profile(frame, nbins=None, exclude=None, centre=None):
    """Fluid x-velocity averaged in nbins equal y-bins across [-d, d]
    (default: one bin per lattice row, 2d/dx), against the analytic slip
    Poiseuille profile of the scene (fb, nu, d, Llo, Lup).

    exclude=w leaves out the fluid with |x - X| < w (periodic distance),
    X = `centre` or the ellipse centre fitted by :func:`ellipse_pose`."""
    if frame.velocities is None:
        raise ValueError("the dump has no vx, vy columns")
    s = frame.scene
    d = s["d"]
    nbins = int(round(2 * d / s["dx"])) if nbins is None else int(nbins)
    m = frame.of_type(s.get("fluid_type", 1))
    excl = None
    if exclude:
        X = ellipse_pose(frame).x if centre is None else centre
        L = frame.Lx
        dxp = np.mod(frame.positions[:, 0] - X + L / 2, L) - L / 2
        m &= np.abs(dxp) >= exclude
        excl = (float(X), float(exclude))
    y, u = frame.positions[m, 1], frame.velocities[m, 0]
    k = np.floor((y + d) / (2 * d) * nbins).astype(int)
    ok = (k >= 0) & (k < nbins)
    cnt = np.bincount(k[ok], minlength=nbins)
    tot = np.bincount(k[ok], u[ok], minlength=nbins)
    with np.errstate(invalid="ignore", divide="ignore"):
        ubin = np.where(cnt > 0, tot / np.maximum(cnt, 1), np.nan)
    yc = -d + (np.arange(nbins) + 0.5) * 2 * d / nbins
    ua = poiseuille_slip(yc, d, s["fb"], s["nu"], Llo=s.get("Llo", 0.0), Lup=s.get("Lup", 0.0))
    v = cnt > 0
    l2 = float(np.linalg.norm(ubin[v] - ua[v]) / np.linalg.norm(ua[v])) if v.any() else math.nan
    return Profile(y=yc, u=ubin, u_analytic=ua, count=cnt, l2=l2, excluded=excl)


@dataclass
class Grid:
    x: np.ndarray            # (nx,) cell centres
    y: np.ndarray            # (ny,)
    p: np.ndarray            # (ny, nx) p / (0.5 rho0 U0^2), NaN without fluid


def pressure_grid(frame, nx=200, ny=None, chi=None, mask_body=True, shift=0.0):
    """Pressure c^2 (rho - rho0) + chi (default the scene's) of the fluid on the cell centres of a
    uniform nx x ny grid over [xlo, xhi) x [-d, d] (ny default: keeps the
    cells square), by :func:`interpolate`, normalised by 0.5 rho0 U0^2.
    NaN without a fluid particle within the kernel's support and, with mask_body, inside the
    fitted ellipse (when the frame has body particles). shift: the field is
    sampled at x + shift (periodic), the grid keeps its x."""
    s = frame.scene
    d, L, x0 = s["d"], frame.Lx, frame.lo[0]
    ny = max(1, int(round(nx * 2 * d / L))) if ny is None else int(ny)
    gx = x0 + (np.arange(nx) + 0.5) * L / nx
    gy = -d + (np.arange(ny) + 0.5) * 2 * d / ny
    X, Y = np.meshgrid(x0 + np.mod(gx + shift - x0, L), gy)
    p = interpolate(frame, np.column_stack([X.ravel(), Y.ravel()]), pressure(frame, chi))
    p = p.reshape(ny, nx) / _p_scale(s)
    if mask_body and frame.of_type(s.get("body_type", 4)).any():
        from .locate import body_frame
        pose = ellipse_pose(frame)
        xb, yb = body_frame(X, Y, pose.x, pose.y, pose.theta, L)
        p[(xb / s["a"]) ** 2 + (yb / s["b"]) ** 2 < 1.0] = np.nan
    return Grid(x=gx, y=gy, p=p)


@dataclass
class SurfacePressure:
    gamma: np.ndarray        # polar angle from the major axis, [0, 2 pi)
    p: np.ndarray            # p / (0.5 rho0 U0^2) at the probes
    pny: np.ndarray          # p n_y (lab-frame y component of the outward normal)
    points: np.ndarray       # probe positions (M, 2)
    normals: np.ndarray      # outward unit normals (M, 2)
    pose: Pose


def surface_pressure(frame, ngamma=180, offset=0.5, chi=None):
    """Fluid pressure at probes `offset` dx outside the ellipse surface along
    the outward normal, at ngamma polar angles gamma in [0, 2 pi) from the
    major axis (pose from :func:`ellipse_pose`), normalised by 0.5 rho0 U0^2."""
    s = frame.scene
    pose = ellipse_pose(frame)
    gamma = 2 * math.pi * np.arange(ngamma) / ngamma
    surf, nrm = ellipse_surface(pose, s["a"], s["b"], gamma)
    probes = surf + offset * s["dx"] * nrm
    p = interpolate(frame, probes, pressure(frame, chi)) / _p_scale(s)
    return SurfacePressure(gamma=gamma, p=p, pny=p * nrm[:, 1], points=probes, normals=nrm,
                           pose=pose)


def pressure_grid_mean(frames, nx=200, ny=None, chi=None):
    """The mean of :func:`pressure_grid` over frames, in the frame moving
    with the body's centre along x: each frame is sampled shifted by its
    body's x minus the last frame's, so the body stays where the last frame
    has it (its rotation over the frames is not undone). A cell is NaN where
    any frame has no fluid or the body. Averaging N frames lowers the
    acoustic noise of weakly compressible SPH, uncorrelated from frame to
    frame when they are more than an acoustic time h/c apart, by sqrt(N)."""
    frames = list(frames)
    if not frames:
        raise ValueError("pressure_grid_mean: no frames")
    last = frames[-1]
    has_body = last.of_type(last.scene.get("body_type", 4)).any()
    x_last = ellipse_pose(last).x if has_body else 0.0
    grids = []
    for f in frames:
        dx = 0.0
        if has_body:
            L = f.Lx
            dx = (ellipse_pose(f).x - x_last + L / 2) % L - L / 2
        grids.append(pressure_grid(f, nx=nx, ny=ny, chi=chi, shift=dx))
    return Grid(x=grids[-1].x, y=grids[-1].y, p=np.mean([g.p for g in grids], axis=0))


def surface_pressure_mean(frames, ngamma=180, offset=0.5, chi=None):
    """The mean of :func:`surface_pressure` over frames at each angle gamma
    from the body's major axis (a body-fixed angle); p n_y from the mean p
    and the last frame's normals, whose pose it returns."""
    sps = [surface_pressure(f, ngamma=ngamma, offset=offset, chi=chi) for f in frames]
    if not sps:
        raise ValueError("surface_pressure_mean: no frames")
    last = sps[-1]
    p = np.mean([sp.p for sp in sps], axis=0)
    return SurfacePressure(gamma=last.gamma, p=p, pny=p * last.normals[:, 1], points=last.points,
                           normals=last.normals, pose=last.pose)


def summary(frame, nbins=None, exclude=None, ngamma=180):
    """JSON-safe dict: the velocity-profile L2 error, the ellipse pose and
    the surface-pressure extremes (value and gamma) of a frame."""
    prof = velocity_profile(frame, nbins=nbins, exclude=exclude)
    ks = kernel_settings(frame.scene)
    out = dict(step=frame.step, frame=frame.index, profile_l2=prof.l2, nbins=len(prof.y),
               exclude=prof.excluded, kernel=ks.name, h=ks.h, chi=ks.chi,
               assumed=list(ks.assumed))
    if frame.of_type(frame.scene.get("body_type", 4)).any():
        sp = surface_pressure(frame, ngamma=ngamma)
        out["pose"] = dict(x=sp.pose.x, y=sp.pose.y, theta=sp.pose.theta, n=sp.pose.n)
        for name, v in (("p", sp.p), ("pny", sp.pny)):
            if np.isfinite(v).any():
                lo, hi = int(np.nanargmin(v)), int(np.nanargmax(v))
                out[name + "_min"] = dict(value=float(v[lo]), gamma=float(sp.gamma[lo]))
                out[name + "_max"] = dict(value=float(v[hi]), gamma=float(sp.gamma[hi]))
        out["surface_nan"] = int(np.isnan(sp.p).sum())
    return out


def swirl_profile_error(dump, r_in, r_out, u_exact, nbins=10):
    """Relative RMS error of the azimuthal velocity about the origin, averaged
    in `nbins` radial bins between r_in and r_out (the average removes the
    particles' scatter), against u_exact(r) at each bin's mean radius, over
    the RMS of u_exact; from the last frame of a dump with x, y, vx, vy."""
    fr = read_text_frame(dump, _frame_offsets(dump)[-1])
    col = {c: fr["data"][:, k] for k, c in enumerate(fr["columns"])}
    x, y, vx, vy = col["x"], col["y"], col["vx"], col["vy"]
    r = np.hypot(x, y)
    ut = (-vx * y + vy * x) / r
    edges = np.linspace(r_in, r_out, nbins + 1)
    k = np.clip(np.digitize(r, edges) - 1, 0, nbins - 1)
    rb = np.array([r[k == i].mean() for i in range(nbins)])
    ub = np.array([ut[k == i].mean() for i in range(nbins)])
    ue = u_exact(rb)
    return float(np.sqrt(np.mean((ub - ue) ** 2) / np.mean(ue ** 2)))
