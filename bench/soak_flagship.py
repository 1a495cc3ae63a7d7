"""Print the balance of a run of bench/in.soak_flagship (sph_slip.soak):
atoms, momentum change against the outside impulse, health.

usage: /usr/bin/python3 soak_flagship.py [RUNDIR]   (default: .)
"""
import sys

from sph_slip.soak import balance

if __name__ == "__main__":
    b = balance(sys.argv[1] if len(sys.argv) > 1 else ".")
    for k, v in b.items():
        print(f"{k:10s} {v}")
