"""The balance of the flagship soak (bench/in.soak_flagship):

- atoms: the same count in every sample (thermo_modify lost error stops a run
  that loses one);
- momentum: the change of the fluid's and the body's x momentum between the
  first and the last sample against the time integral of the outside force
  (body force on fluid and body minus the fluid's force on the walls),
  integrated from fix ave/time's block averages over every step (with the
  trapezoid's end correction: the kick takes the mean force of a step); relative to
  the integral of the body force alone (the scale of the balance);
- health: the WARNING lines of the log, and whether the wall repulsion (an
  outside force the balance leaves out) ever acted.
"""
import pathlib
import re

import numpy as np


def balance(rundir="."):
    rd = pathlib.Path(rundir)
    mom = np.loadtxt(rd / "soak_momentum.dat", comments="#")     # time Px Py atoms drho Fx
    frc = np.loadtxt(rd / "soak_force.dat", comments="#")        # step Fx Fy rep
    log = (rd / "log.lammps").read_text()
    step = frc[:, 0]
    t = mom[:, 0]
    dt = float(re.findall(r"^fix sph/tvf: timestep (\S+) =", log, re.M)[-1])
    # the force blocks that lie between the first and the last momentum sample
    t_blocks = step * dt
    inside = (t_blocks > t[0] + 0.5 * dt) & (t_blocks <= t[-1] + 0.5 * dt)
    nblock = int(round((step[1] - step[0])))
    # the velocity is kicked with the mean of the forces at the two ends of a
    # step (trapezoid); the block averages sum the forces at the steps after
    # the first sample: take half of the end forces back
    impulse = frc[inside, 1].sum() * nblock * dt - 0.5 * dt * (mom[-1, 5] - mom[0, 5])
    m = re.search(r"^SOAK_MASS (\S+) SOAK_FB (\S+)", log, re.M)
    mass, fb = float(m.group(1)), float(m.group(2))
    dP = mom[-1, 1] - mom[0, 1]
    scale = abs(fb) * mass * (t[-1] - t[0])
    warnings = [ln for ln in log.splitlines() if ln.startswith("WARNING")]
    return dict(samples=len(t), t0=t[0], t1=t[-1], atoms=sorted(set(mom[:, 3].astype(int))),
                dP=dP, impulse=impulse, mismatch=dP - impulse, scale=scale,
                relative=abs(dP - impulse) / scale, drho_max=mom[:, 4].max(),
                drho_last=mom[-1, 4], repulsion=frc[:, 3].max(), warnings=len(warnings),
                dt=dt)

