#!/usr/bin/env python3
"""Markdown tables from bench_accuracy's JSON lines (stdin or a file)."""
import json
import sys

VARIANTS = [
    ("heatgeo default", "heatgeo default (auto)"),
    ("heatgeo refined", "heatgeo refined"),
    ("heatgeo iDT flips", "heatgeo iDT flips"),
    ("heatgeo cotan", "heatgeo cotan"),
    ("plain heat method", "plain heat method"),
    ("CGAL direct", "CGAL direct"),
    ("CGAL intrinsic Delaunay", "CGAL iDT"),
]


def pct(x):
    if x is None:
        return "n/a"
    if x > 10:
        return ">1000%"
    return f"{100 * x:.2f}%"


def regions(src):
    """One row per (mesh, variant): all compared vertices, near and far."""
    print("| mesh | vertices | truth | compared | variant | mean rel. | max abs / diam. "
          "| near: mean rel. | near: max / diam. | far: mean rel. | far: max / diam. | non-finite |")
    print("|---|---:|---|---:|---|---:|---:|---:|---:|---:|---:|---:|")
    for line in src:
        line = line.strip()
        if not line:
            continue
        r = json.loads(line)
        print(f"| {r['mesh']} | {r['vertices']} | {r['truth']} | {r['compared']} | {r['variant']} "
              f"| {pct(r['mean_rel'])} | {pct(r['max_abs_over_diam'])} "
              f"| {pct(r['near_mean_rel'])} | {pct(r['near_max_abs_over_diam'])} "
              f"| {pct(r['far_mean_rel'])} | {pct(r['far_max_abs_over_diam'])} | {r['nonfinite']} |")


def main():
    args = sys.argv[1:]
    if args and args[0] == "--regions":
        regions(open(args[1]) if len(args) > 1 else sys.stdin)
        return
    src = open(args[0]) if args else sys.stdin
    rows = {}
    order = []
    for line in src:
        line = line.strip()
        if not line:
            continue
        r = json.loads(line)
        key = r["mesh"]
        if key not in rows:
            rows[key] = {"vertices": r["vertices"], "truth": r["truth"]}
            order.append(key)
        rows[key][r["variant"]] = r
    shown = [(v, label) for v, label in VARIANTS if label]
    print("Mean relative error (and max absolute error / diameter):\n")
    print("| mesh | vertices | truth | flips | inserted | auto | "
          + " | ".join(l for _, l in shown) + " |")
    print("|---|---:|---|---:|---:|---|" + "---:|" * len(shown))
    for key in order:
        row = rows[key]
        flips = row.get("heatgeo iDT flips", {}).get("flips", "")
        inserted = row.get("heatgeo refined", {}).get("inserted", "")
        auto = "refined" if row.get("heatgeo default", {}).get("refined") else "flips"
        cells = []
        for v, _ in shown:
            r = row.get(v)
            if r is None:
                cells.append("failed")
                continue
            cell = f"{pct(r['mean_rel'])} ({pct(r['max_abs_over_diam'])})"
            if r["nonfinite"]:
                cell += f", {r['nonfinite']} non-finite"
            cells.append(cell)
        print(f"| {key} | {row['vertices']} | {row['truth']} | {flips} | {inserted} | {auto} | "
              + " | ".join(cells) + " |")
    print("\n99th percentile of the absolute error / diameter:\n")
    print("| mesh | " + " | ".join(l for _, l in shown) + " |")
    print("|---|" + "---:|" * len(shown))
    for key in order:
        row = rows[key]
        cells = [pct(row[v]["p99_abs_over_diam"]) if v in row else "failed" for v, _ in shown]
        print(f"| {key} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
