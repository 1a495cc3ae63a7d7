"""The balance of the flagship soak (bench/in.soak_flagship):

- atoms: the same count in every sample (thermo_modify lost error stops a run
  that loses one);
- momentum: the change of the fluid's and the body's momentum (x and y)
  between the first and the last sample against the time integral of the
  outside force (body force on fluid and body minus the force on the wall
  atoms: the fluid's and any body-wall SPH contact's),
  integrated from fix ave/time's block averages over every step (with the
  trapezoid's end correction: the kick takes the mean force of a step); relative to
  the integral of the body force alone (the scale of the balance);
- health: the WARNING lines of the log, and whether the wall repulsion (an
  outside force the balance leaves out) ever acted.
"""
import pathlib
import re

import numpy as np


def _impulse(frc, mom, col_avg, col_end, inside, nblock, dt):
    """The time integral of a force from its block averages over the steps
    after the first momentum sample, with the trapezoid's end correction: the
    kick takes the mean of the forces at the two ends of a step."""
    return frc[inside, col_avg].sum() * nblock * dt - 0.5 * dt * (mom[-1, col_end] - mom[0, col_end])


def balance(rundir="."):
    rd = pathlib.Path(rundir)
    mom = np.loadtxt(rd / "soak_momentum.dat", comments="#")     # time Px Py atoms drho Fx Fy
    frc = np.loadtxt(rd / "soak_force.dat", comments="#")        # step Fx Fy rep
    log = (rd / "log.lammps").read_text()
    m = re.search(r"^SOAK_MASS (\S+) SOAK_FB (\S+) SOAK_DT (\S+)", log, re.M)
    if not m:
        raise ValueError(f"{rd / 'log.lammps'}: no SOAK_MASS line: not a run of bench/in.soak_flagship")
    mass, fb, dt = (float(m.group(k)) for k in (1, 2, 3))
    step, t = frc[:, 0], mom[:, 0]
    # the force blocks that lie between the first and the last momentum sample
    inside = (step * dt > t[0] + 0.5 * dt) & (step * dt <= t[-1] + 0.5 * dt)
    nblock = int(round(step[1] - step[0]))
    impulse = _impulse(frc, mom, 1, 5, inside, nblock, dt)
    impulse_y = _impulse(frc, mom, 2, 6, inside, nblock, dt)
    dP, dPy = mom[-1, 1] - mom[0, 1], mom[-1, 2] - mom[0, 2]
    scale = abs(fb) * mass * (t[-1] - t[0])
    warnings = [ln for ln in log.splitlines() if ln.startswith("WARNING")]
    return dict(samples=len(t), t0=t[0], t1=t[-1], atoms=sorted(set(mom[:, 3].astype(int))),
                dP=dP, impulse=impulse, mismatch=dP - impulse, scale=scale,
                relative=abs(dP - impulse) / scale,
                dPy=dPy, impulse_y=impulse_y, relative_y=abs(dPy - impulse_y) / scale,
                drho_max=mom[:, 4].max(), drho_last=mom[-1, 4], repulsion=frc[:, 3].max(),
                warnings=len(warnings), dt=dt)
