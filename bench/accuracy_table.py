#!/usr/bin/env python3
"""Markdown tables from bench_accuracy's JSON lines (bench/accuracy.sh writes them).

usage: accuracy_table.py accuracy.jsonl [--large accuracy-large.jsonl]
                         [--doc docs/accuracy-results.md --machine machine.md --command CMD]
       accuracy_table.py --regions accuracy-large.jsonl

Prints the tables; with --doc, also writes the whole generated page (the
machine description, the command, the tables).
"""
import argparse
import json
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import gendoc  # noqa: E402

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


def load(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def regions(rows):
    """One row per (mesh, variant): all compared vertices, near and far."""
    out = ["| mesh | vertices | truth | compared | variant | mean rel. | max abs / diam. "
           "| near: mean rel. | near: max / diam. | far: mean rel. | far: max / diam. | non-finite |",
           "|---|---:|---|---:|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        out.append(f"| {r['mesh']} | {r['vertices']:,} | {r['truth']} | {r['compared']:,} | {r['variant']} "
                   f"| {pct(r['mean_rel'])} | {pct(r['max_abs_over_diam'])} "
                   f"| {pct(r['near_mean_rel'])} | {pct(r['near_max_abs_over_diam'])} "
                   f"| {pct(r['far_mean_rel'])} | {pct(r['far_max_abs_over_diam'])} | {r['nonfinite']} |")
    return "\n".join(out)


def by_mesh(lines):
    rows, order = {}, []
    for r in lines:
        key = r["mesh"]
        if key not in rows:
            rows[key] = {"vertices": r["vertices"], "truth": r["truth"]}
            order.append(key)
        rows[key][r["variant"]] = r
    return rows, order


def tables(lines):
    rows, order = by_mesh(lines)
    shown = [(v, label) for v, label in VARIANTS if label]
    out = ["Mean relative error (and max absolute error / diameter):", "",
           "| mesh | vertices | truth | flips | inserted | auto | " + " | ".join(l for _, l in shown) + " |",
           "|---|---:|---|---:|---:|---|" + "---:|" * len(shown)]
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
        out.append(f"| {key} | {row['vertices']} | {row['truth']} | {flips} | {inserted} | {auto} | "
                   + " | ".join(cells) + " |")
    out += ["", "99th percentile of the absolute error / diameter:", "",
            "| mesh | " + " | ".join(l for _, l in shown) + " |",
            "|---|" + "---:|" * len(shown)]
    for key in order:
        row = rows[key]
        cells = [pct(row[v]["p99_abs_over_diam"]) if v in row else "failed" for v, _ in shown]
        out.append(f"| {key} | " + " | ".join(cells) + " |")
    return "\n".join(out)


INTRO = """
Every heatgeo variant and CGAL 5.5's two heat-method modes against exact
geodesics (CGAL's `Surface_mesh_shortest_path`) or analytic distances (great
circles on the icosphere, straight lines on the 2000:1 strip), from three
spread source vertices per mesh. t = h² (h the input's mean edge length),
except for the refined triangulation (see [algorithm.md](algorithm.md)).
"+slivers" splits half the faces at a random point just inside an edge,
making needles and slivers. The diameter is the largest exact distance from
the sources. "flips" counts the intrinsic Delaunay flips, "inserted" the
vertices the refinement inserts, "auto" what the default chose. What the
columns mean for the design: [accuracy.md](accuracy.md).
"""

LARGE_INTRO = """
## Large meshes: near and far from the source

heatgeo only, three spread sources each: an icosphere against great circles
at every vertex, and fandisk subdivided 1-to-4 four times against CGAL's exact
distances on the original mesh, compared at its original vertices (flat
subdivision keeps the surface). "near" is where the truth is at most 20% of
the diameter, "far" at least 60%.
"""


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--regions":
        print(regions(load(sys.argv[2])))
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("accuracy")
    ap.add_argument("--large", help="bench_accuracy's lines for the large meshes (LARGE=1)")
    ap.add_argument("--doc", help="write the generated page here")
    ap.add_argument("--machine", help="machine.py's description (a file)")
    ap.add_argument("--command", default="bench/accuracy.sh", help="the command that produced the data")
    args = ap.parse_args()
    body = tables(load(args.accuracy))
    if args.large:
        body += "\n\n" + LARGE_INTRO.strip() + "\n\n" + regions(load(args.large))
    else:
        body += "\n\nThe large-mesh tables are generated by `LARGE=1 bench/accuracy.sh`."
    print(body)
    if args.doc:
        machine = pathlib.Path(args.machine).read_text() if args.machine else "- not recorded"
        gendoc.write(args.doc, gendoc.page("Accuracy results", machine, args.command, INTRO,
                                           "## Results\n\n" + body))


if __name__ == "__main__":
    main()
