"""Where a density finding lies: its atom's distance from the ellipse's
surface and from the nearer wall, in lattice spacings, at the finding's step.

fix sph/tvf names the position of the fluid atom with the largest density
deviation in each warning. In the study's runs most of the largest ones sit
in the gap of about one spacing that the body-wall repulsion keeps between
the body and a wall (doc/integration.rst, "Where the largest deviations
sit"), where no kernel support fits, rather than in the bulk: a sound speed
does not change that. :func:`annotate` adds to each density finding

* ``at``: the atom's position (x, y) from the warning;
* ``body_dx``: its signed distance from the ellipse's surface (negative
  inside), at the body's X, Y, theta of traj.dat at that step;
* ``wall_dx``: its distance from the nearer wall plane (y = +-d);
* ``where``: ``gap`` within NEAR of both the body and a wall, ``body`` or
  ``wall`` within NEAR of one of them only, else ``bulk``.

NEAR is two thirds of the kernel's cutoff radius (scene.json's rc; 3 dx if
it has none): 2 spacings for the scenes' kernels, so that a ``gap`` atom's
kernel reaches both surfaces.
"""
import math
import re

import numpy as np

NEAR_OF_RC = 2.0 / 3.0
_AT = re.compile(r"deviates [0-9.eE+-]+% from rho0 at \(([0-9.eE+-]+), ([0-9.eE+-]+)")
_NPHI = 4096


def ellipse_distance(u, v, a, b):
    """Signed distance of the point (u, v), in the ellipse's own frame
    (semi-axes a along u, b along v), from its boundary: negative inside.
    From the nearest of _NPHI points of the boundary, refined by Newton steps
    on the angle of the nearest point (accurate to round-off for a, b of the
    study's shapes)."""
    phi = np.linspace(0.0, 2.0 * np.pi, _NPHI, endpoint=False)
    k = int(np.argmin(np.hypot(u - a * np.cos(phi), v - b * np.sin(phi))))
    p = float(phi[k])
    for _ in range(8):
        # f(p) = d/dp |P(p) - (u, v)|^2 / 2
        c, s = math.cos(p), math.sin(p)
        f = (a * c - u) * (-a * s) + (b * s - v) * (b * c)
        df = (a * s) ** 2 + (b * c) ** 2 + (a * c - u) * (-a * c) + (b * s - v) * (-b * s)
        if df <= 0.0:
            break
        p -= f / df
    dist = min(math.hypot(u - a * math.cos(p), v - b * math.sin(p)),
               float(np.min(np.hypot(u - a * np.cos(phi), v - b * np.sin(phi)))))
    return -dist if (u / a) ** 2 + (v / b) ** 2 < 1.0 else dist


def body_frame(x, y, X, Y, theta, lx):
    """(u, v): the points (x, y) (scalars or arrays) in the frame of a body
    at (X, Y) with its major axis at theta (counter-clockwise from +x), the
    nearest periodic image in x (box length lx)."""
    ddx = np.mod(x - X + 0.5 * lx, lx) - 0.5 * lx
    ddy = y - Y
    c, s = math.cos(theta), math.sin(theta)
    return c * ddx + s * ddy, -s * ddx + c * ddy


def locate(x, y, body, scene):
    """dict(body_dx, wall_dx, where) of a fluid atom at (x, y) with the body
    at body = (X, Y, theta) in box units (X, Y of the centre) and scene the
    case's scene.json (a, b, d, dx, Lx, rc; walls at y = +-d, periodic in x)."""
    a, b, d, dx, lx = (float(scene[k]) for k in ("a", "b", "d", "dx", "Lx"))
    u, v = body_frame(x, y, *body, lx)
    body_dx = float(ellipse_distance(u, v, a, b)) / dx
    wall_dx = (d - abs(y)) / dx
    near = NEAR_OF_RC * float(scene.get("rc", 3.0 * dx)) / dx
    near_body, near_wall = body_dx < near, wall_dx < near
    where = "gap" if near_body and near_wall else "body" if near_body else \
        "wall" if near_wall else "bulk"
    return dict(body_dx=body_dx, wall_dx=wall_dx, where=where)


def annotate(findings, traj, scene, dt):
    """Add at, body_dx, wall_dx and where (module docstring) to each density
    finding of findings (runner.parse_health) whose line names a position,
    with traj the columns of traj.dat (classify.load_traj; X, Y in units of
    d) and dt the step's length; returns findings. Steps outside traj's time
    span are not located."""
    t = np.asarray(traj["time"], float)
    d = float(scene["d"])
    for f in findings or []:
        if f.get("kind") != "density":
            continue
        m = _AT.search(f.get("line", ""))
        if not m:
            continue
        x, y = float(m.group(1)), float(m.group(2))
        f["at"] = [x, y]
        ts = f["step"] * dt
        if not t.size or ts < t[0] - 1e-9 or ts > t[-1] + 1e-9:
            continue
        body = (float(np.interp(ts, t, traj["X"])) * d, float(np.interp(ts, t, traj["Y"])) * d,
                float(np.interp(ts, t, traj["theta"])))
        f.update(locate(x, y, body, scene))
    return findings
