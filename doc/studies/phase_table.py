#!/usr/bin/python3
"""A phase diagram as an RST table (doc/reproduction.rst): one row per value
of --y, one column per value of --x, each cell the motion of that case and
its Y/d (mean of the classified window), from sweeps' CSVs
(``python3 -m sph_slip table DIR --csv F``). A cell with several cases
(several starts) lists each. Given CSVs of several levels, a cell shows the
finest level that has it (the finer level stands, issue 15), marked
"[b/dx N]" when it is not the coarsest of the table; --merged writes those
rows as one CSV.

    /usr/bin/python3 doc/studies/phase_table.py doc/studies/scenario1_re10_res5.csv --x Lup --y beta
"""
import argparse
import csv
from collections import defaultdict

from sph_slip.plots import param_value    # an empty cell: the deck's default

SHORT = {"lying": "lying", "standing": "standing", "tumbling": "tumbling", "leaning": "leaning",
         "rolling": "rolling", "inclined": "inclined", "oscillating": "oscill."}


def keep_row(row, scenario, Re):
    # an empty slip length is the deck's default, 0
    L = {k: float(row.get(k) or 0.0) for k in ("Lup", "Llo", "Le")}
    if Re is not None and float(row.get("Re") or "nan") != Re:
        return False
    if scenario == 1:
        return L["Lup"] == L["Llo"] and L["Le"] == 0.0
    if scenario == 2:
        return L["Llo"] == 0.0 and L["Le"] == 0.0
    if scenario == 3:
        return L["Lup"] == 0.0 and L["Llo"] == 0.0
    return True


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", nargs="+")
    ap.add_argument("--merged", help="write the rows shown (finest level per cell) to this CSV")
    ap.add_argument("--scenario", type=int, choices=(1, 2, 3),
                    help="only the rows of this scenario: 1 Lup = Llo, no ellipse slip; 2 slip on "
                         "the upper wall only; 3 on the ellipse only (an empty slip length is 0)")
    ap.add_argument("--Re", type=float, help="only the rows of this Re")
    ap.add_argument("--x", default="Lup")
    ap.add_argument("--y", default="beta")
    ap.add_argument("--xlabel", default=None)
    a = ap.parse_args()
    rows, fields = defaultdict(list), []
    for path in a.csv:
        with open(path, newline="") as f:
            rd = csv.DictReader(f)
            fields += [k for k in rd.fieldnames if k not in fields]
            for row in rd:
                if keep_row(row, a.scenario, a.Re):
                    xv, yv = (param_value({k: float(row[k])} if row.get(k) else {}, k) for k in (a.x, a.y))
                    rows[(float(yv), float(xv))].append(row)
    if not rows:
        raise SystemExit("phase_table: no row of the CSVs passes the filters")
    coarsest = min(int(r["res"]) for rs in rows.values() for r in rs)
    cells, shown = {}, []
    for key, rs in rows.items():
        finest = max(int(r["res"]) for r in rs)
        keep = [r for r in rs if int(r["res"]) == finest]
        shown += keep
        mark = f" [b/dx {finest}]" if finest != coarsest else ""
        cells[key] = [f"{SHORT.get(r['motion'], r['motion'] or '-')} "
                      f"{float(r['y_eq']):+.2f}{mark}" if r["y_eq"] else f"{r['motion'] or '-'}{mark}"
                      for r in keep]
    if a.merged:
        with open(a.merged, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields, restval="")
            w.writeheader()
            for r in sorted(shown, key=lambda r: tuple(float(param_value({k: float(r[k])} if r.get(k) else {}, k))
                                                       for k in (a.y, a.x))):
                w.writerow(r)
    ys = sorted({k[0] for k in cells})
    xs = sorted({k[1] for k in cells})
    head = [a.y] + [f"{a.xlabel or a.x} = {x:g}" for x in xs]
    body = [[f"{y:g}"] + [", ".join(cells.get((y, x), ["(not run)"])) for x in xs] for y in ys]
    widths = [max(len(r[k]) for r in [head] + body) for k in range(len(head))]
    rule = "  ".join("=" * w for w in widths)
    line = lambda r: "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip()
    print("\n".join([rule, line(head), rule] + [line(r) for r in body] + [rule]))


if __name__ == "__main__":
    main()
