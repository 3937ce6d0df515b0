#!/usr/bin/env python3
"""Markdown tables from bench_accuracy's JSON lines (bench/accuracy.sh writes them).

usage: accuracy_table.py accuracy.jsonl [--large accuracy-large.jsonl]
                         [--list accuracy-list.jsonl --mesh-list bench/accuracy-meshes.txt]
                         [--doc docs/accuracy-results.md --machine machine.md --command CMD]
       accuracy_table.py --regions accuracy-large.jsonl
       accuracy_table.py --list-only accuracy-list.jsonl --mesh-list FILE
                         [--doc docs/accuracy-results.md --machine machine.md --command CMD]

Prints the tables; with --doc, also writes the whole generated page (the
machine description, the command, the tables). --list-only rewrites only the
page's block of the default on the mesh list (LIST_BLOCK), with its own machine
and command, and leaves the rest of the page as it is.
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


# The default's bounds on every real mesh of 2k-50k vertices (docs/accuracy.md).
MEAN_BOUND = 0.01
MAX_BOUND = 0.02
LIST_BLOCK = "default-list"

LIST_INTRO = """
## The default on every real mesh of 2k-50k vertices

The default settings only, on every mesh of bench/accuracy-meshes.txt (all of
libcgal-demo's data/meshes/ of 2k-50k vertices, but the eight kept aside for
independent checks), from three spread source vertices each, against CGAL's
exact `Surface_mesh_shortest_path`. A mesh passes with a mean relative error
of at most 1% and a largest absolute error of at most 2% of the diameter (the
largest exact distance from the sources). "method" is what the default
method (auto) answers with: exact geodesics where prepare's accuracy check
(1k-10k vertices: heat against exact from three other sources, "check"
giving its mean and max, and its time in ms) found the heat method over
0.8% mean or 1.6% max error, the heat method otherwise. "query" is the
median wall time of one single-source query by that method, "prepare" the
preparation's (the check included), both on the machine above.
"""


def left_out(mesh_list):
    """(name, reason) of each '# left out: NAME: REASON' line of the mesh list."""
    out = []
    for line in pathlib.Path(mesh_list).read_text().splitlines():
        if line.startswith("# left out:"):
            name, _, reason = line[len("# left out:"):].strip().partition(": ")
            out.append((name, reason))
    return out


def list_table(lines, mesh_list):
    """The default's errors per listed mesh, pass/fail, the worst named, then the left out."""
    rows = [r for r in lines if "skipped" not in r and r["variant"] == "heatgeo default"]
    out = ["| mesh | vertices | operator vertices | method | mean rel. | max abs / diam. | check | query ms | prepare ms | result |",
           "|---|---:|---:|---|---:|---:|---:|---:|---:|---|"]
    failed = []
    for r in rows:
        ok = r["mean_rel"] is not None and r["max_abs_over_diam"] is not None and \
            r["mean_rel"] <= MEAN_BOUND and r["max_abs_over_diam"] <= MAX_BOUND and not r["nonfinite"]
        if not ok:
            failed.append(r["mesh"])
        verdict = "pass" if ok else "**fail**"
        if r["nonfinite"]:
            verdict += f", {r['nonfinite']} non-finite"
        check = (f"{pct(r['check_mean_rel'])} / {pct(r['check_max_abs'])}, {r['check_ms']:.0f}"
                 if r.get("checked") else "–")
        out.append(f"| {r['mesh']} | {r['vertices']:,} | {r['vertices'] + r['inserted']:,} "
                   f"| {r.get('method', 'heat')} | {pct(r['mean_rel'])} | {pct(r['max_abs_over_diam'])} "
                   f"| {check} "
                   f"| {r['query_ms']:.1f} | {r['prepare_ms']:.0f} | {verdict} |")
    if rows:
        worst_mean = max(rows, key=lambda r: r["mean_rel"] or 0)
        worst_max = max(rows, key=lambda r: r["max_abs_over_diam"] or 0)
        out += ["", f"{len(rows) - len(failed)} of {len(rows)} meshes pass"
                + (f"; failing: {', '.join(failed)}." if failed else "."),
                f"Worst mean relative error: {worst_mean['mesh']}, {pct(worst_mean['mean_rel'])}. "
                f"Worst max absolute error: {worst_max['mesh']}, {pct(worst_max['max_abs_over_diam'])} "
                "of the diameter."]
    skipped = [(r["mesh"], r["skipped"]) for r in lines if "skipped" in r] + left_out(mesh_list)
    if skipped:
        out += ["", "Left out:", ""] + [f"- {name}: {reason}" for name, reason in skipped]
    return "\n".join(out)


def list_block(lines, mesh_list, machine=None, command=None):
    """The mesh-list section between its markers, with the machine when given apart."""
    parts = [LIST_INTRO.strip(), ""]
    if machine:
        parts += ["Machine:", "", machine.strip(), "", f"Command: `{command}`", ""]
    parts.append(list_table(lines, mesh_list))
    return "\n".join(parts)


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--regions":
        print(regions(load(sys.argv[2])))
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("accuracy", nargs="?")
    ap.add_argument("--list", help="bench_accuracy --default-only lines for the mesh list")
    ap.add_argument("--list-only", help="as --list, rewriting only the page's list block")
    ap.add_argument("--mesh-list", default="bench/accuracy-meshes.txt")
    ap.add_argument("--large", help="bench_accuracy's lines for the large meshes (LARGE=1)")
    ap.add_argument("--doc", help="write the generated page here")
    ap.add_argument("--machine", help="machine.py's description (a file)")
    ap.add_argument("--command", default="bench/accuracy.sh", help="the command that produced the data")
    args = ap.parse_args()
    if args.list_only:
        machine = pathlib.Path(args.machine).read_text() if args.machine else None
        block = list_block(load(args.list_only), args.mesh_list, machine, args.command)
        print(block)
        if args.doc:
            gendoc.replace_block(args.doc, LIST_BLOCK, block)
        return
    body = tables(load(args.accuracy))
    if args.list:
        body = (f"<!-- {LIST_BLOCK}:begin -->\n" + list_block(load(args.list), args.mesh_list)
                + f"\n<!-- {LIST_BLOCK}:end -->\n\n## All variants\n\n" + body)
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
