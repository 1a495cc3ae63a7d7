#!/usr/bin/python3
"""Largest stable acoustic time-step coefficient C of fix sph/tvf (density staged).

    source build/env.sh
    /usr/bin/python3 bench/cfl_scan.py [--lmp LMP] [--only CASE ...]
                                       [--C 0.25 0.5 ...] [--extend 2.0 2.8 ...]
                                       [--no-verify] [--force] [--reanalyse]
                                       [--fixed-in-time]
    (all of it, serially on one core: about 25 minutes on a quiet core)

The acoustic limit of the automatic time step is dt_acoustic = C h / c
(fix sph/tvf keyword dt/acoustic C; the default is C = 0.25).  This script
runs, one lmp process at a time on 1 MPI rank, with fluid_opts
"density staged dt/acoustic C":

* the flagship ellipse (examples/ellipse/in.ellipse with
  examples/common/ellipse_channel.lmp), b/dx 5, the deck's default start
  (X0 2, Y0 0.2, theta0 0), to t = 2: beta 1.1, 1.4, 2.0 at Re 10 and Re 1,
  and beta 1.4 Re 10 with Lup = Llo = 0.3 (wall slip) or Le = 1.0 (ellipse
  slip);
* Taylor-Green (examples/taylor_green/in.taylor_green) at Re 1000, n 40,
  delta 0, pb = c^2 = 100, to t = 3 (also C = 0.6, 0.8);
* extras: the ellipse beta 1.4 Re 10 at cfac 40 (c = 400, the acoustic
  limit binds up to C = 2.5) to t = 0.5; beta 1.4 Re 10 and Taylor-Green
  with the density summation every 2.5/C steps (fixed in time) and
  Taylor-Green with reset 0, to see whether the C dependence comes from
  "reset 10" counting steps; wall slip also at C = 0.85.

Before each run, a probe (the same deck with tend 0) reads the line
"fix sph/tvf: timestep X = F x min(acoustic A, viscous V, body force B)".
When the time step of a coefficient equals the one of a coefficient already
run for that case (another limit binds), the run would be bit-identical and
is not repeated (its row says "same dt as C = ..."); with verification on
(the default) the largest coefficient of such a group is still run once and
its trajectory is compared with the first one.  C = 1.4 runs only if
the C = 1.0 run finished without NaN (--extend C ... adds further
coefficients on the same condition).

Strict verdict (column stable): lmp ends normally with the deck's final
print, nothing is NaN, no "WARNING: Fix sph/tvf" is printed (density
deviation above 3% or fluid beyond a wall), and (ellipse) |Y - Y_ref|/d <=
--tol-y and |theta - theta_ref| <= --tol-theta degrees at t_end against the
smallest coefficient run for the case (C = 0.125 at Re 10), or
(Taylor-Green) the kinetic energy never exceeds 1.05 x the exact decay
0.25 exp(-16 pi^2 t/Re) (the KE-rise criterion of bench/stability_map.py)
and the fitted amplitude at t = 3 is within --tol-amp of the reference's.

The ellipse's end state is sensitive to any perturbation (it tumbles in
t = 1.5-2), so each Re 10 case also has a twin at C = 0.25 started 1e-6 d
higher (Y0 0.200001): its distance from the C = 0.25 run is the noise floor
of an end-point comparison.  Relative verdict (column stable_rel): finished,
no NaN or error, a density WARNING only if its deviation exceeds 1.25 x the
one the reference run printed, and |dY|/d and |d theta| at t_end within
2 x the larger of the C = 0.25 run's deviation and the noise floor.

The deck files are copied to bench/results/cfl/decks/<md5>/ at the start and
the copies are run (--no-snapshot runs the live files).

Run directories: bench/results/cfl/<case>/C<C>/ (stdout.txt, log.lammps,
traj.dat or tg.dat, result.json, launch.json); a run that sph_slip.launch
has cached (launch.json: the same command and deck files) is not run again
(--force re-runs).  Table: bench/results/cfl/cfl_scan.csv.
"""
import argparse
import csv
import json
import math
import os
import pathlib
import re
import sys

import numpy as np

from sph_slip import launch
from sph_slip.stability import load_table  # one reader for both benches

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
OUT = HERE / "results" / "cfl"
# every run states how the transport shift and the density reset follow the
# step: METHOD.md's (dt/reference none, the scan of results/cfl) or, with
# --fixed-in-time, as for a step of at most the reference step (the default
# of fix sph/tvf since 17 Dec 2026; results/cfl_fixed). Since the night of 17
# Dec 2026 the reference is min(0.25 h/c, 0.125 h^2/nu) (dt/reference/viscous
# 0.125); the results/cfl_fixed* runs before it had the acoustic reference
# alone: --opts "dt/reference/viscous none" reproduces them
REFERENCE_OPTS = " dt/reference 0.25"
METHOD_OPTS = " dt/reference none"
STEP_OPTS = METHOD_OPTS        # the mode of this run (main)
EXTRA_OPTS = ""                # --opts: further fix sph/tvf keywords of every run
VARY = "acoustic"              # --vary: the coefficient C sets dt/acoustic or dt/viscous
ELLIPSE = ROOT / "examples" / "ellipse" / "in.ellipse"
ELLIPSE_COMMON = ROOT / "examples" / "common" / "ellipse_channel.lmp"
TG = ROOT / "examples" / "taylor_green" / "in.taylor_green"
DECKS_MD5 = "live"
SNAP = {}   # live deck path -> snapshot copy (see snapshot_decks)


def snapshot_decks():
    """Copy the three deck files to results/cfl/decks/<md5>/ and run those, so
    that an edit of the examples during the scan cannot mix two versions."""
    import hashlib
    import shutil
    h = hashlib.md5(b"".join(p.read_bytes() for p in (ELLIPSE, ELLIPSE_COMMON, TG))).hexdigest()[:10]
    d = OUT / "decks" / h
    d.mkdir(parents=True, exist_ok=True)
    for p in (ELLIPSE, ELLIPSE_COMMON, TG):
        if not (d / p.name).exists():
            shutil.copy2(p, d / p.name)
        SNAP[str(p)] = str(d / p.name)
    return h

C_LIST = [0.125, 0.25, 0.35, 0.5, 0.7, 1.0]
C_IF_STABLE = [1.4]          # run only if the previous coefficient was stable


def ellipse_case(name, beta, Re, Lup=0.0, Llo=0.0, Le=0.0, tend=2.0, Cs=None, Y0=None,
                 twin_of=None, **more):
    v = dict(beta=beta, Re=Re, Lup=Lup, Llo=Llo, Le=Le, res=5, tend=tend,
             common=str(ELLIPSE_COMMON), **more)
    if Y0 is not None:
        v["Y0"] = Y0
    return dict(name=name, kind="ellipse", deck=ELLIPSE, vars=v, d=beta * 0.5,
                Cs=list(Cs or C_LIST), twin_of=twin_of)


def twin(base, dY0=1e-6):
    """The case with the start moved by dY0 (in d) at C = 0.25 and 1.4: how far two
    runs that differ by a tiny perturbation end apart (the noise floor of an
    end-point comparison)."""
    return ellipse_case(base["name"] + "_Y0pert", base["vars"]["beta"], base["vars"]["Re"],
                        base["vars"]["Lup"], base["vars"]["Llo"], base["vars"]["Le"],
                        base["vars"]["tend"], Cs=[0.25, 1.4], Y0=0.2 + dY0, twin_of=base["name"])


def tg_case(name, Re=1000.0, n=40, c=10.0, tend=3.0):
    v = dict(Re=Re, n=n, c=c, delta=0.0, pb=c * c, tend=tend)
    # 0.6 and 0.8 bracket the failure between 0.5 and 1.0 (a run costs seconds)
    return dict(name=name, kind="tg", deck=TG, vars=v, Re=Re, Cs=sorted(C_LIST + [0.6, 0.8]))


CASES = [
    ellipse_case("ell_b1.4_Re10", 1.4, 10),
    ellipse_case("ell_b1.1_Re10", 1.1, 10),
    ellipse_case("ell_b2.0_Re10", 2.0, 10),
    # c = 160 here (the slip profile's peak 1.6 U0): acoustic binds up to C = 1.0
    ellipse_case("ell_b1.4_Re10_wallslip0.3", 1.4, 10, Lup=0.3, Llo=0.3,
                 Cs=sorted(C_LIST + [0.85])),
    ellipse_case("ell_b1.4_Re10_Le1", 1.4, 10, Le=1.0),
    tg_case("tg_Re1000_n40"),
    # Re 1: the viscous limit binds; no C = 0.125 reference is needed
    ellipse_case("ell_b1.4_Re1", 1.4, 1, Cs=[0.25] + C_LIST[2:]),
    ellipse_case("ell_b1.1_Re1", 1.1, 1, Cs=[0.25] + C_LIST[2:]),
    ellipse_case("ell_b2.0_Re1", 2.0, 1, Cs=[0.25] + C_LIST[2:]),
]
CASES += [twin(c) for c in CASES[:5]]      # noise floor of the Re 10 ellipse cases
# an extra: Mach 0.025 (cfac 40, c = 400), where the acoustic limit binds up to
# C = 0.125 h c / nu = 2.5; to t = 0.5 only (before the tumble)
CASES += [ellipse_case("ell_b1.4_Re10_cfac40_t0.5", 1.4, 10, tend=0.5, cfac=40,
                       Cs=[0.125, 0.25, 0.5, 0.7, 1.0, 1.2])]
# extras: is the C dependence that of the density summation every 10 *steps*?
# reset_per_time: reset = 2.5/C steps (fixed interval in time); reset 0: none
CASES += [dict(ellipse_case("ell_b1.4_Re10_resetpertime", 1.4, 10, Cs=[0.125, 0.25, 0.5]),
               reset_per_time=True, no_extra=True),
          dict(tg_case("tg_Re1000_n40_resetpertime"), Cs=[0.125, 0.25, 0.5], reset_per_time=True,
               no_extra=True),
          dict(tg_case("tg_Re1000_n40_reset0"), Cs=[0.125, 0.25, 0.5, 1.0], no_extra=True)]
CASES[-1]["vars"]["reset"] = 0
TIMES = (0.5, 1.0)                          # ellipse: deviations also at these times

DT_RE = re.compile(r"fix sph/tvf: timestep (\S+) = (\S+) x min\(acoustic (\S+), viscous (\S+), "
                   r"body force (\S+)\)")


FORCE = False                  # --force: run even when sph_slip.launch has the run cached


def _launch_args(deck, vars_):
    """Deck and variables as run: the snapshot copies (see snapshot_decks)."""
    return (SNAP.get(str(deck), str(deck)),
            {str(k): SNAP.get(str(v), launch.fmt(v)) for k, v in vars_.items()})


def cached_run(lmp, deck, vars_, wd):
    """The run sph_slip.launch has cached for this command and these deck
    files (launch.json in wd), or None."""
    d, v = _launch_args(deck, vars_)
    return None if FORCE else launch.lookup(d, wd, v, lmp=lmp, echo="none")


def run_lmp(lmp, deck, vars_, wd, timeout, cache_failures=False):
    """One lmp process on 1 MPI rank in wd (sph_slip.launch, cached): (return
    code, stdout+stderr, wall s, command)."""
    d, v = _launch_args(deck, vars_)
    r = launch.run(d, wd, v, lmp=lmp, echo="none", timeout=timeout, cache=True,
                   cache_failures=cache_failures, force=FORCE)
    if not r.cached:
        (wd / "stdout.txt").write_text(r.output)
    return r.rc, r.output, r.wall, r.cmd


def dt_line(out):
    m = DT_RE.search(out)
    if not m:
        return None
    dt, f, a, v, b = (float(x) for x in m.groups())
    lim = {"acoustic": a, "viscous": v, "body force": b}
    return dict(dt=dt, frac=f, acoustic=a, viscous=v, body=b, binding=min(lim, key=lim.get))


def thermo_rows(out):
    """All thermo rows after the last header line 'Step ...': (header, array)."""
    blocks = re.split(r"^\s*Step ", out, flags=re.M)
    if len(blocks) < 2:
        return [], np.zeros((0, 0))
    last = blocks[-1].splitlines()
    head = ["Step"] + last[0].split()
    rows = []
    for line in last[1:]:
        if line.startswith("Loop time"):
            break
        parts = line.split()
        if len(parts) != len(head):
            continue            # a WARNING between thermo rows
        try:
            rows.append([float(x) for x in parts])
        except ValueError:
            continue
    return head, np.array(rows).reshape(-1, len(head))




def interp_at(t, y, t0, tol=1e-9):
    """y at t0 by linear interpolation (t sorted, duplicates removed); a t0 up
    to tol beyond the last time takes the last value (the step count is
    floor(tend/dt + 0.5), so a run can stop up to dt/2 short of tend)."""
    t, idx = np.unique(t, return_index=True)
    y = np.asarray(y)[idx]
    if len(t) == 0 or t0 > t[-1] + tol or t0 < t[0] - 1e-9:
        return float("nan")
    return float(np.interp(t0, t, y))


def analyse(case, out, rc, wd):
    """Health and end state of one finished run."""
    res = dict(rc=rc)
    res.update(dt_line(out) or {})
    res["finished"] = rc == 0 and ("ellipse: beta=" in out or "Taylor-Green Re=" in out)
    errs = re.findall(r"^ERROR.*$", out, re.M)
    res["error"] = errs[0][:200] if errs else ""
    # in.taylor_green's final print reads compute amp, which is current only
    # when the step count is a multiple of the fix print interval (20): the
    # run itself has ended ("Loop time" of the second run) when this fails
    res["print_failed"] = bool(errs and "is not current" in errs[0]
                               and len(re.findall(r"^Loop time", out, re.M)) >= 2)
    if res["print_failed"]:
        res["finished"], res["error"] = True, ""
    res["tvf_warnings"] = len(re.findall(r"WARNING: Fix sph/tvf", out))
    res["other_warnings"] = len(re.findall(r"^WARNING", out, re.M)) - res["tvf_warnings"]
    res["first_warning"] = next(iter(re.findall(r"^WARNING.*$", out, re.M)), "")[:200]
    # the largest deviation a density WARNING printed (the check is every 100
    # steps and repeats only when the deviation has doubled)
    dev = [float(x) / 100 for x in re.findall(r"density deviates ([0-9.]+)% from rho0", out)]
    res["warn_drho_max"] = max(dev) if dev else 0.0
    m = re.search(r"WARNING: Fix sph/tvf \S+ step (\d+)", out)
    res["warn_first_step"] = int(m.group(1)) if m else ""
    after = out.split("Step", 1)[-1]
    res["nan"] = bool(re.search(r"\b-?(nan|inf)\b", after, re.I))
    head, th = thermo_rows(out)
    tend = case["vars"]["tend"]
    if case["kind"] == "ellipse":
        tr = load_table(wd / "traj.dat", 11)
        if len(th) and "v_Yd" in head:  # add the last thermo row (the final step)
            last = th[-1]
            row = [last[head.index("Time")], np.nan, last[head.index("v_Yd")],
                   last[head.index("v_th")]]
            tt = np.concatenate([tr[:, 0], [row[0]]]) if len(tr) else np.array([row[0]])
            yy = np.concatenate([tr[:, 2], [row[2]]]) if len(tr) else np.array([row[2]])
            aa = np.concatenate([tr[:, 3], [row[3]]]) if len(tr) else np.array([row[3]])
        else:
            tt, yy, aa = tr[:, 0], tr[:, 2], tr[:, 3]
        res["nan"] = res["nan"] or (len(tr) > 0 and not np.all(np.isfinite(tr[:, :7])))
        res["t_last"] = float(tt.max()) if len(tt) else 0.0
        tol = 0.51 * res.get("dt", 0.0)
        res["Y_end"] = interp_at(tt, yy, tend, tol)
        res["theta_end_deg"] = math.degrees(interp_at(tt, aa, tend, tol))
        for t0 in TIMES:
            res[f"Y_t{t0:g}"] = interp_at(tt, yy, t0)
            res[f"theta_t{t0:g}_deg"] = math.degrees(interp_at(tt, aa, t0))
        res["drho_max_thermo"] = (float(np.nanmax(th[:, head.index("f_tvf[2]")]))
                                  if len(th) else float("nan"))
        if len(tr):
            res["gap_min"] = float(np.nanmin(tr[:, 7:9]))
    else:
        tg = load_table(wd / "tg.dat", 5)   # time max|u| exp(-8pi^2 t/Re) drho amp
        res["nan"] = res["nan"] or (len(tg) > 0 and not np.all(np.isfinite(tg)))
        res["t_last"] = float(tg[-1, 0]) if len(tg) else 0.0
        res["drho_max_thermo"] = float(np.nanmax(tg[:, 3])) if len(tg) else float("nan")
        if len(tg):
            res["drho_max_t"] = float(tg[int(np.nanargmax(tg[:, 3])), 0])
            late = tg[:, 0] >= 0.5
            res["drho_max_after_t0.5"] = float(np.nanmax(tg[late, 3])) if late.any() else float("nan")
        for t0 in (1.0, 3.0):
            if len(tg):
                tol = 20.5 * res.get("dt", 0.0)    # tg.dat is written every 20 steps
                res[f"amp_ratio_t{t0:g}"] = interp_at(tg[:, 0], tg[:, 4] / tg[:, 2], t0, tol)
                res[f"amp_t{t0:g}"] = interp_at(tg[:, 0], tg[:, 4], t0, tol)
        if len(th) and "f_tvf[3]" in head:
            t = th[:, head.index("Time")]
            ke = th[:, head.index("f_tvf[3]")]
            ref = 0.25 * np.exp(-16 * np.pi ** 2 * t / case["Re"])
            r = ke / ref
            res["ke_ratio_max"] = float(np.nanmax(r))
            res["ke_ratio_max_t"] = float(t[int(np.nanargmax(r))])
            # KE at t = 1 and 3 from the thermo rows (every 500 steps), log-interpolated
            for t0 in (1.0, 3.0):
                res[f"ke_ratio_t{t0:g}"] = float(np.exp(interp_at(t, np.log(np.maximum(r, 1e-300)), t0)))
        m = re.search(r"final kinetic energy (\S+)", out)
        if m:
            ke = float(m.group(1))
            res["ke_ratio_end"] = ke / (0.25 * math.exp(-16 * math.pi ** 2 * tend / case["Re"]))
        elif len(th) and "f_tvf[3]" in head and abs(th[-1, head.index("Time")] - tend) < 0.01:
            t1 = th[-1, head.index("Time")]
            res["ke_ratio_end"] = th[-1, head.index("f_tvf[3]")] / (
                0.25 * math.exp(-16 * math.pi ** 2 * t1 / case["Re"]))
    res["healthy"] = bool(res["finished"] and not res["nan"] and res["tvf_warnings"] == 0
                          and not res["error"])
    return res


def case_vars(case, C):
    """The deck variables of one run; reset_per_time keeps the density
    summation interval fixed in time (every 10 steps at C = 0.25)."""
    v = dict(case["vars"], fluid_opts=f"density staged dt/{VARY} {C:g}" + STEP_OPTS + EXTRA_OPTS)
    # (with the reference step the reset interval already follows time)
    if case.get("reset_per_time") and STEP_OPTS == METHOD_OPTS:
        v["reset"] = max(1, round(2.5 / C))
    return v


def probe(case, C, args):
    """The time step line of the deck with dt/acoustic C (the deck run with tend 0)."""
    vars_ = dict(case_vars(case, C), tend=0.0)
    vars_.update({"traj": "probe_traj.dat"} if case["kind"] == "ellipse" else {"out": "probe_tg.dat"})
    wd = OUT / case["name"] / f"C{C:g}" / "probe"
    _, out, _, _ = run_lmp(args.lmp, case["deck"], vars_, wd, 120)
    return dt_line(out)


def run_one(case, C, args):
    vars_ = case_vars(case, C)
    wd = OUT / case["name"] / f"C{C:g}"
    rj = wd / "result.json"
    hit = cached_run(args.lmp, case["deck"], vars_, wd)   # sph_slip.launch's cache
    if hit is not None and hit.rc != -15:
        old = json.loads(rj.read_text()) if rj.exists() else {}
        if old.get("key") == hit.key and not args.reanalyse:
            print(f"  {case['name']} C={C:g}: cached", flush=True)
            return old["row"]
        row = analyse(case, hit.output, hit.rc, wd)
        row.update(wall_s=round(hit.wall, 1), ran=True)
        rj.write_text(json.dumps(dict(key=hit.key, cmd=hit.cmd, row=row), indent=1, default=str))
        print(f"  {case['name']} C={C:g}: cached, re-analysed", flush=True)
        return row
    for f in ("traj.dat", "tg.dat", "log.lammps", "scene.json"):
        (wd / f).unlink(missing_ok=True)
    rc, out, wall, cmd = run_lmp(args.lmp, case["deck"], vars_, wd, args.timeout,
                                 cache_failures=True)
    row = analyse(case, out, rc, wd)
    row.update(wall_s=round(wall, 1), ran=True, decks=DECKS_MD5)
    key = launch.cached(wd).key                          # the launch.json just written
    rj.write_text(json.dumps(dict(key=key, cmd=cmd, row=row), indent=1, default=str))
    print(f"  {case['name']} C={C:g}: dt {row.get('dt', float('nan')):g} ({row.get('binding')}), "
          f"rc {rc}, finished {row['finished']}, tvf warnings {row['tvf_warnings']}, "
          f"drho {row.get('drho_max_thermo', float('nan')):.4g}, {wall:.0f} s", flush=True)
    return row


def do_case(case, args):
    """Probe every coefficient, run one per distinct time step (and, with
    verification, the largest coefficient of each group of equal time steps)."""
    Cs = [c for c in case["Cs"] + C_IF_STABLE + args.extend if not args.C or c in args.C]
    if case.get("twin_of") or case.get("no_extra"):
        Cs = [c for c in case["Cs"] if not args.C or c in args.C]
        conditional = set()
    else:
        conditional = set(C_IF_STABLE + args.extend)
    probes = {}
    for C in Cs:
        p = probe(case, C, args)
        if p is None:
            print(f"  {case['name']} C={C:g}: probe failed", flush=True)
            continue
        probes[C] = p
    groups = {}
    for C in probes:
        groups.setdefault(probes[C]["dt"], []).append(C)
    rows = []
    for C in probes:
        p = probes[C]
        g = groups[p["dt"]]
        prev = rows[-1] if rows else {}
        if C in conditional and prev and not (prev.get("finished") and not prev.get("nan")):
            print(f"  {case['name']} C={C:g}: skipped (C={prev.get('C', 0):g} did not finish)", flush=True)
            continue
        row = dict(case=case["name"], C=C, steps_per_time=1.0 / p["dt"],
                   **{k: p[k] for k in ("dt", "binding", "acoustic", "viscous", "body")})
        first = g[0]
        if C != first and not (args.verify and C == g[-1]):
            base = next(r for r in rows if r["C"] == first)
            row.update({k: v for k, v in base.items() if k not in row})
            row.update(same_dt_as=first, ran=False, wall_s=0.0)
            print(f"  {case['name']} C={C:g}: dt {p['dt']:g} ({p['binding']}) = dt of C={first:g}: "
                  f"not run", flush=True)
        else:
            res = run_one(case, C, args)
            row.update({k: v for k, v in res.items() if k not in ("C", "case")})
            row["same_dt_as"] = first if C != first else ""
        rows.append(row)
    compare(case, rows, args)
    return rows


def compare(case, rows, args):
    """Deviations from the smallest-C run of the case, and the verdict."""
    ran = [r for r in rows if r.get("ran")]
    if not ran:
        return
    ref = min(ran, key=lambda r: r["C"])
    for r in rows:
        r["ref_C"] = ref["C"]
        if case["kind"] == "ellipse":
            # Y_end is already Y/d (traj.dat column 3)
            r["dY_over_d"] = abs(r.get("Y_end", np.nan) - ref.get("Y_end", np.nan))
            r["dtheta_deg"] = abs(r.get("theta_end_deg", np.nan) - ref.get("theta_end_deg", np.nan))
            for t0 in TIMES:
                r[f"dY_t{t0:g}"] = abs(r.get(f"Y_t{t0:g}", np.nan) - ref.get(f"Y_t{t0:g}", np.nan))
                r[f"dtheta_t{t0:g}"] = abs(r.get(f"theta_t{t0:g}_deg", np.nan)
                                         - ref.get(f"theta_t{t0:g}_deg", np.nan))
            close = (r["dY_over_d"] <= args.tol_y and r["dtheta_deg"] <= args.tol_theta)
        else:
            a, a0 = r.get("amp_t3", np.nan), ref.get("amp_t3", np.nan)
            r["damp_rel_t3"] = abs(a / a0 - 1)
            close = (r.get("ke_ratio_max", np.inf) <= 1.05 and r["damp_rel_t3"] <= args.tol_amp)
        r["close"] = bool(close)
        r["stable"] = bool(r.get("healthy", False) and close)
    if args.verify:
        for r in rows:
            if r.get("ran") and r.get("same_dt_as") not in ("", None):
                base = next(b for b in rows if b["C"] == r["same_dt_as"])
                if case["kind"] == "ellipse":
                    r["dup_diff"] = max(abs(r["Y_end"] - base["Y_end"]),
                                        abs(r["theta_end_deg"] - base["theta_end_deg"]))
                else:
                    r["dup_diff"] = abs(r["amp_t3"] - base["amp_t3"])


FIELDS = ["case", "C", "dt", "binding", "acoustic", "viscous", "body", "steps_per_time", "ran",
          "same_dt_as", "finished", "rc", "error", "nan", "tvf_warnings", "other_warnings",
          "first_warning", "print_failed", "warn_first_step", "warn_drho_max", "drho_max_thermo", "drho_max_t", "drho_max_after_t0.5", "t_last", "Y_end", "theta_end_deg", "ref_C",
          "dY_over_d", "dtheta_deg", "Y_t0.5", "theta_t0.5_deg", "dY_t0.5", "dtheta_t0.5",
          "Y_t1", "theta_t1_deg", "dY_t1", "dtheta_t1", "gap_min", "amp_t1", "amp_t3", "amp_ratio_t1",
          "amp_ratio_t3", "ke_ratio_t1", "ke_ratio_t3", "ke_ratio_end", "ke_ratio_max",
          "ke_ratio_max_t", "damp_rel_t3", "dup_diff", "healthy", "close", "stable", "floor_dY", "floor_dtheta",
          "stable_rel", "wall_s", "decks"]


def verdicts(allrows):
    """Relative verdicts.  Ellipse: the end-point deviation from the reference
    must stay within 2 x the larger of the C = 0.25 run's deviation and the
    noise floor (the Y0-perturbed twins against the unperturbed runs at the
    same C), and a density WARNING only counts if its deviation exceeds 1.25 x
    the one the reference run printed (0 if it printed none).  Taylor-Green:
    finished, no NaN, KE <= 1.05 x the exact decay, and the largest density
    deviation of tg.dat (every 20 steps) at most 1.25 x the reference's (the
    amplitude's distance from the reference is reported, not judged: it
    depends on the steps per density reset, see the reset cases)."""
    by = {}
    for r in allrows:
        by.setdefault(r["case"], []).append(r)
    for case in CASES:
        if not (case.get("twin_of") and case["name"] in by and case["twin_of"] in by):
            continue
        for t in by[case["name"]]:
            b = next((r for r in by[case["twin_of"]] if r["C"] == t["C"]), None)
            if b is not None and "Y_end" in b:
                t["ref_C"] = f"{case['twin_of']} C={t['C']:g}"
                t["dY_over_d"] = abs(t["Y_end"] - b["Y_end"])
                t["dtheta_deg"] = abs(t["theta_end_deg"] - b["theta_end_deg"])
                for t0 in TIMES:
                    t[f"dY_t{t0:g}"] = abs(t[f"Y_t{t0:g}"] - b[f"Y_t{t0:g}"])
                    t[f"dtheta_t{t0:g}"] = abs(t[f"theta_t{t0:g}_deg"] - b[f"theta_t{t0:g}_deg"])
    for case in CASES:
        if case["kind"] != "ellipse" or case.get("twin_of") or case["name"] not in by:
            continue
        rows = by[case["name"]]
        ref = min((r for r in rows if r.get("ran")), key=lambda r: r["C"])
        r25 = next((r for r in rows if r["C"] == 0.25), None)
        tws = [t for t in by.get(case["name"] + "_Y0pert", []) if "dY_over_d" in t]
        floor_y = max([r25.get("dY_over_d", 0.0) if r25 and r25 is not ref else 0.0]
                      + [t["dY_over_d"] for t in tws])
        floor_t = max([r25.get("dtheta_deg", 0.0) if r25 and r25 is not ref else 0.0]
                      + [t["dtheta_deg"] for t in tws])
        for r in rows:
            warn_ok = r.get("warn_drho_max", 0.0) <= 1.25 * ref.get("warn_drho_max", 0.0)
            ok = r.get("finished") and not r.get("nan") and not r.get("error") and warn_ok
            near = (r.get("dY_over_d", np.inf) <= max(2 * floor_y, 1e-12)
                    and r.get("dtheta_deg", np.inf) <= max(2 * floor_t, 1e-12))
            r["floor_dY"], r["floor_dtheta"] = floor_y, floor_t
            r["stable_rel"] = bool(ok and (near or r is ref))
    for case in CASES:   # Taylor-Green: the density peak relative to the reference's
        if case["kind"] != "tg" or case["name"] not in by:
            continue
        rows = by[case["name"]]
        ref = min((r for r in rows if r.get("ran")), key=lambda r: r["C"])
        for r in rows:
            ok = r.get("finished") and not r.get("nan") and not r.get("error")
            ok = ok and r.get("drho_max_thermo", np.inf) <= 1.25 * ref.get("drho_max_thermo", 0.0)
            r["stable_rel"] = bool(ok and r.get("ke_ratio_max", np.inf) <= 1.05)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--lmp", default=os.environ.get("SPH_SLIP_LMP", str(ROOT / "build" / "lammps-build" / "lmp")))
    ap.add_argument("--only", nargs="*", default=[], help="case names (default: all)")
    ap.add_argument("--C", nargs="*", type=float, default=[], help="only these coefficients")
    ap.add_argument("--extend", nargs="*", type=float, default=[],
                    help="more coefficients after 1.4, each only if the previous one is healthy")
    ap.add_argument("--no-verify", dest="verify", action="store_false",
                    help="do not run the largest C of a group with the same dt")
    ap.add_argument("--force", action="store_true")
    ap.add_argument("--no-snapshot", dest="snapshot", action="store_false",
                    help="run the live example decks, not a copy taken at the start")
    ap.add_argument("--reanalyse", action="store_true",
                    help="re-read the stored output of cached runs (no lmp run)")
    ap.add_argument("--timeout", type=float, default=900)
    ap.add_argument("--tol-y", type=float, default=1e-3, help="|dY|/d at t_end (default 1e-3)")
    ap.add_argument("--tol-theta", type=float, default=0.2, help="|d theta| deg (default 0.2)")
    ap.add_argument("--tol-amp", type=float, default=0.01,
                    help="Taylor-Green: relative amplitude difference at t = 3 (default 0.01)")
    ap.add_argument("--csv", default=None, help="table (default: cfl_scan.csv in the results folder)")
    ap.add_argument("--fixed-in-time", action="store_true",
                    help="runs with 'dt/reference 0.25' (the default) instead of 'dt/reference "
                         "none' (METHOD.md's step-tied shift and reset); results in "
                         "bench/results/cfl_fixed/")
    ap.add_argument("--opts", default="",
                    help="further fix sph/tvf keywords of every run, e.g. 'dt/viscous 0.35'")
    ap.add_argument("--vary", choices=("acoustic", "viscous"), default="acoustic",
                    help="C is the coefficient of dt/acoustic (default) or of dt/viscous")
    ap.add_argument("--tag", default="",
                    help="results in bench/results/cfl<_fixed><_TAG>/ (keeps scans apart)")
    args = ap.parse_args()
    global OUT, STEP_OPTS, EXTRA_OPTS, VARY, FORCE
    FORCE = args.force
    if args.fixed_in_time:
        OUT, STEP_OPTS = HERE / "results" / "cfl_fixed", REFERENCE_OPTS
    if args.tag:
        OUT = OUT.with_name(OUT.name + "_" + args.tag)
    EXTRA_OPTS = (" " + args.opts) if args.opts else ""
    VARY = args.vary
    args.csv = args.csv or str(OUT / "cfl_scan.csv")
    OUT.mkdir(parents=True, exist_ok=True)
    global DECKS_MD5
    DECKS_MD5 = snapshot_decks() if args.snapshot else "live"
    print(f"decks: {DECKS_MD5}", flush=True)
    os.environ["LD_LIBRARY_PATH"] = (str(pathlib.Path(args.lmp).resolve().parent) + ":"
                                     + os.environ.get("LD_LIBRARY_PATH", ""))
    allrows = []
    csv_path = pathlib.Path(args.csv)
    old = []
    if csv_path.exists():  # keep the rows of cases not run this time
        with open(csv_path) as f:
            old = list(csv.DictReader(f))
    names = set()
    for case in CASES:
        if args.only and case["name"] not in args.only:
            continue
        names.add(case["name"])
        print(case["name"], flush=True)
        allrows += do_case(case, args)
    verdicts(allrows)
    keep = [r for r in old if r["case"] not in names]
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in keep:
            w.writerow({k: r.get(k, "") for k in FIELDS})
        for r in allrows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v)
                        for k, v in ((k, r.get(k, "")) for k in FIELDS)})
    print(f"wrote {csv_path}")


if __name__ == "__main__":
    sys.exit(main())
