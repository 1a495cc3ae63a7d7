#!/usr/bin/python3
"""Side-by-side speed benchmark: SPH_SLIP against LAMMPS' SPH package on the
same scene, in one invocation, on 1 and 2 MPI ranks.

    /usr/bin/python3 bench/run_bench.py [--steps 1000] [--ranks 1 2] [--cases fluid channel ellipse]
                                        [--simd scalar avx2 avx512] [--layout list clusters]

Prints ns per atom per step (wall time of the timed run / (steps x atoms),
the fastest of --repeat interleaved runs),
the SPH_SLIP / LAMMPS ratio and the 2-rank speedup, and writes
bench/results/<case>.csv.  Needs build/env.sh (cmake/build.sh).

--simd runs the SPH_SLIP deck once per pair kernel variant (SPH_SLIP_SIMD;
variants this CPU lacks are left out), interleaved with the others, and
prints each variant's ratio to LAMMPS and to the scalar kernel. --layout
does the same for the layouts of the vector passes (SPH_SLIP_SIMD_LAYOUT:
LAMMPS' half list or clusters; pair_style sph/tvf simd/layout)."""
import argparse
import csv
import datetime
import os
import pathlib
import re
import subprocess
import tempfile

from sph_slip import launch
from sph_slip.machine import cpu_flags, cpu_model, loop_times

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent

CASES = {
    # case: (scene include, {code: deck})
    "fluid": ("scene_periodic.lmp", {"sph_slip": "in.fluid_sph_slip", "lammps": "in.fluid_lammps"}),
    "channel": ("scene_channel.lmp", {"sph_slip": "in.channel_sph_slip", "lammps": "in.channel_lammps"}),
    # a 3D periodic box (16,000 particles): the layouts in 3D
    "fluid3d": ("scene_periodic3d.lmp", {"sph_slip": "in.fluid3d_sph_slip", "lammps": "in.fluid3d_lammps"}),
    # the flagship scene at the paper's resolution (beta 1.4, b/dx 20): the
    # channel above plus the ellipse; LAMMPS' SPH package has no rigid body
    "ellipse": ("../examples/common/ellipse_channel.lmp", {"sph_slip": "in.ellipse_sph_slip"}),
    # the same at b/dx 10 (11,000 particles)
    "ellipse10": ("../examples/common/ellipse_channel.lmp", {"sph_slip": "in.ellipse_sph_slip"},
                  {"res": 10}),
    # the study's flow: Re 10, the fluid started on the no-slip Poiseuille
    # profile, so that the atoms move from the first step and LAMMPS rebuilds
    # the neighbour list as often as in a developed run (about every 5 steps;
    # the scenes above start at rest and hardly rebuild in a benchmark's steps)
    "ellipse10flow": ("../examples/common/ellipse_channel.lmp", {"sph_slip": "in.ellipse_sph_slip"},
                      {"res": 10, "Re": 10, "developed": 1}),
}

# CPU flags each pair kernel variant needs (as __builtin_cpu_supports checks them)
SIMD_NEEDS = {"scalar": (), "auto": (), "portable": (), "avx2": ("avx2", "fma"), "avx512": ("avx512f", "avx512dq")}


def host_line():
    """lscpu's model name and the number of CPUs /proc/cpuinfo lists with avx512f."""
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        model = re.search(r"^Model name:\s*(.*)$", out, re.M).group(1).strip()
    except (OSError, AttributeError):
        model = cpu_model()
    try:
        with open("/proc/cpuinfo") as f:
            n512 = sum(1 for line in f if line.startswith("flags") and "avx512f" in line.split())
    except OSError:
        n512 = 0
    return f"lscpu model {model!r}; grep -c avx512f /proc/cpuinfo: {n512}"


def cpu_times():
    """Aggregate (total, steal) jiffies from /proc/stat (0, 0 where absent)."""
    try:
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
        return sum(v[:8]), v[7] if len(v) > 7 else 0
    except OSError:
        return 0, 0


def run(deck, scene, ranks, steps, simd=None, extra=None, cpu=None):
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    if simd:
        if simd[0]:
            env["SPH_SLIP_SIMD"] = simd[0]
        if simd[1]:
            env["SPH_SLIP_SIMD_SUM"] = simd[1]
        if len(simd) > 2 and simd[2]:
            env["SPH_SLIP_SIMD_LAYOUT"] = simd[2]
    # a 1-rank run (lmp without mpirun) on the core given: the virtual cores
    # of one guest can differ in speed by 1.5 times (bench/README.md), so the
    # codes of a comparison must run on the same one; the child inherits it
    pinned = ranks == 1 and cpu is not None and hasattr(os, "sched_setaffinity")
    if pinned:
        saved = os.sched_getaffinity(0)
        os.sched_setaffinity(0, {cpu})
    t0, s0 = cpu_times()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            out = launch.run(HERE / deck, tmp, dict(scene=HERE / scene, nsteps=steps, **(extra or {})),
                             np=ranks,
                             log="none", echo="none", mpi_args=["--bind-to", "core"], env=env,
                             check=True).stdout
    finally:
        if pinned:
            os.sched_setaffinity(0, saved)
    t1, s1 = cpu_times()
    # a virtual machine's hypervisor may take CPU time away ("steal"): a run
    # with much steal measures the host, not the code
    steal = (s1 - s0) / (t1 - t0) if t1 > t0 else 0.0
    t, _, n, natoms = loop_times(out)[-1]
    # LAMMPS' "NN% CPU use" (CPU time per rank / wall time of the loop): on a
    # shared host the loop's CPU time is the steadier measure; both are reported
    cpuuse = re.findall(r"([0-9.]+)% CPU use", out)
    cpu = float(t) * float(cpuuse[-1]) / 100 if cpuuse else float("nan")
    pair = re.findall(r"^Pair\s*\|[^|]*\|\s*([0-9.eE+-]+)", out, re.M)
    modify = re.findall(r"^Modify\s*\|[^|]*\|\s*([0-9.eE+-]+)", out, re.M)
    return (float(t), int(n), int(natoms), float(pair[-1]) if pair else float("nan"),
            float(modify[-1]) if modify else float("nan"), steal, cpu)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--cases", nargs="+", default=list(CASES))
    ap.add_argument("--repeat", type=int, default=3,
                    help="runs per code (interleaved); the fastest counts, as the least disturbed")
    ap.add_argument("--simd", nargs="+", choices=list(SIMD_NEEDS),
                    help="run SPH_SLIP with each of these pair kernel variants (SPH_SLIP_SIMD)")
    ap.add_argument("--sum", nargs="+", choices=["lanes", "ordered"], default=["lanes"],
                    help="with --simd: the simd/sum modes of the vector variants (SPH_SLIP_SIMD_SUM)")
    ap.add_argument("--layout", nargs="+", choices=["auto", "list", "clusters"],
                    help="run SPH_SLIP with each of these layouts of the vector passes "
                         "(SPH_SLIP_SIMD_LAYOUT); with --simd, each variant with each")
    ap.add_argument("--by", choices=["wall", "cpu"], default="wall",
                    help="keep the fastest run and form the ratios by wall time or by the loop's CPU time "
                         "(wall x LAMMPS' CPU use: steadier on a host shared with other jobs)")
    ap.add_argument("--cpu", type=int, metavar="N",
                    help="run the 1-rank runs on core N (taskset-like; default: wherever the "
                         "kernel puts them)")
    args = ap.parse_args()
    if args.cpu is not None and args.cpu not in os.sched_getaffinity(0):
        ap.error(f"--cpu {args.cpu}: not a core this process may use "
                 f"({sorted(os.sched_getaffinity(0))})")
    flags = cpu_flags()
    variants = []
    for v in args.simd or []:
        missing = [f for f in SIMD_NEEDS[v] if f not in flags]
        if missing:
            print(f"simd {v}: left out, this CPU lacks {', '.join(missing)}")
        else:
            variants.append(v)
    outdir = HERE / "results"
    outdir.mkdir(exist_ok=True)
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores; {datetime.datetime.utcnow():%Y-%m-%d %H:%M} UTC")
    print(host_line())
    all_rows = []
    for case in args.cases:
        scene, decks0 = CASES[case][:2]
        extra = CASES[case][2] if len(CASES[case]) > 2 else None
        # code -> (deck, SPH_SLIP_SIMD)
        decks = {}
        for code, deck in decks0.items():
            if code != "sph_slip":
                decks[code] = (deck, None)
                continue
            for lay in args.layout or [None]:
                tail = f"/{lay}" if lay else ""
                if not variants:
                    decks[f"sph_slip{tail}"] = (deck, (None, None, lay) if lay else None)
                for v in variants:
                    if v == "scalar" and lay == "clusters":
                        continue    # clusters need a vector kernel
                    if v in ("scalar", "auto"):
                        decks[f"sph_slip/{v}{tail}"] = (deck, (v, None, lay))
                    else:
                        for sm in args.sum:
                            name = f"sph_slip/{v}" + ("" if sm == "lanes" else "/ordered") + tail
                            decks[name] = (deck, (v, sm, lay))
        rows = []
        for ranks in args.ranks:
            best = {}
            for _ in range(args.repeat):
                for code, (deck, simd) in decks.items():
                    res = run(deck, scene, ranks, args.steps, simd, extra, cpu=args.cpu)
                    key = 0 if args.by == "wall" else 6
                    if code not in best or res[key] < best[code][key]:
                        best[code] = res
            for code in decks:
                t, n, natoms, tpair, tmod, steal, cpu = best[code]
                ns_wall = t / (n * natoms) * 1e9
                ns_cpu = cpu / (n * natoms) * 1e9    # LAMMPS' CPU use is per rank
                ns = ns_wall if args.by == "wall" else ns_cpu
                rows.append(dict(case=case, code=code, ranks=ranks, steps=n, atoms=natoms,
                                 seconds=t, ns_per_atom_step=ns, ns_wall=ns_wall, ns_cpu_per_rank=ns_cpu,
                                 cpu_use=cpu / t, pair_fraction=tpair / t,
                                 modify_fraction=tmod / t, cpu_steal=steal,
                                 core=args.cpu if ranks == 1 else None))
                print(f"{case:8s} {code:22s} {ranks} rank(s): {ns:8.1f} ns/atom/step by {args.by} "
                      f"(wall {ns_wall:.1f}, CPU {ns_cpu:.1f} per rank, CPU use {100 * cpu / t:.0f}%; "
                      f"{natoms} atoms, {n} steps, {t:.2f} s, pair {100 * tpair / t:.0f}%, "
                      f"fixes {100 * tmod / t:.0f}%, CPU steal {100 * steal:.0f}%)")
                all_rows.append(rows[-1])
        by = {(r["code"], r["ranks"]): r["ns_per_atom_step"] for r in rows}
        for ranks in args.ranks:
            for code in decks:
                if code.startswith("sph_slip") and (code, ranks) in by and ("lammps", ranks) in by:
                    print(f"{case:8s} ratio {code}/lammps on {ranks} rank(s): "
                          f"{by[(code, ranks)] / by[('lammps', ranks)]:.3f}")
                if code.startswith("sph_slip/") and ("sph_slip/scalar", ranks) in by and \
                        code != "sph_slip/scalar" and (code, ranks) in by:
                    print(f"{case:8s} ratio {code}/sph_slip/scalar on {ranks} rank(s): "
                          f"{by[(code, ranks)] / by[('sph_slip/scalar', ranks)]:.3f}")
        for code in decks:
            if (code, 1) in by and (code, 2) in by:
                print(f"{case:8s} {code:9s} 2-rank speedup: {by[(code, 1)] / by[(code, 2)]:.2f}")
        with open(outdir / f"{case}.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)


    # what the ellipse (fix rigid/ellipse + its fix sph/slip) adds to the walled channel
    by_all = {(r["case"], r["code"], r["ranks"]): r["ns_per_atom_step"] for r in all_rows}
    code = f"sph_slip/{variants[0]}" if variants else "sph_slip"
    for ranks in args.ranks:
        e, c = by_all.get(("ellipse", code, ranks)), by_all.get(("channel", code, ranks))
        if e and c:
            print(f"ellipse  adds {100 * (e / c - 1):+.1f}% per atom and step to the walled channel "
                  f"on {ranks} rank(s)")


if __name__ == "__main__":
    main()
