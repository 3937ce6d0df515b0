#!/usr/bin/env python3
"""Turns bench_table's JSON lines into the measured block of docs/nearest.md.

usage: nearest_doc.py RESULTS.jsonl --machine MACHINE.md --command CMD --doc docs/nearest.md
"""

from gendoc import block_args, block_header, replace_block


def fmt(x, digits=3):
    return "–" if x is None else f"{x:.{digits}g}" if abs(x) < 1000 else f"{x:.0f}"


def tables(runs):
    out = ["### Distance tables", "",
           "Per row of a square table (the sources are the targets), solved as /table solves "
           "it, against our own single query and CGAL Heat_method_3's per-query time measured "
           "in the same run; the ratio is the median over repetitions of a table against single "
           "queries timed just before it.", "",
           "| mesh | vertices | rows | chunk | per row (ms) | our single query (ms) | "
           "per row / single | CGAL query (ms) | per row / CGAL |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in runs:
        for t in r["tables"]:
            out.append(f"| {r['mesh']} | {r['vertices']} | {t['rows']} | {t['chunk']} | "
                       f"{fmt(t['per_row_ms'])} | {fmt(r['single_query_ms'])} | "
                       f"{fmt(t['ratio_to_single'], 2)} | {fmt(r.get('cgal_query_ms'))} | "
                       f"{fmt(t.get('ratio_to_cgal'), 2)} |")
    out += ["", "Rows per distanceTable (the server's `--table-chunk`):", "",
            "| mesh | rows | chunk | per row (ms) |", "|---|---:|---:|---:|"]
    for r in runs:
        for c in r["chunks"]:
            out.append(f"| {r['mesh']} | {c['rows']} | {c['chunk']} | {fmt(c['per_row_ms'])} |")
    return out


def locators(runs):
    out = ["", "### Closest points", "",
           "One thread. `box`: random points in the bounding box grown by a fifth on each side "
           "(many far inside the body, where the nearest sphere touches much of the surface); "
           "`near`: within 1% of the diagonal of a random vertex, as when snapping clicks or "
           "samples to the surface. "
           "nanoflann: a kd-tree over face centroids, searched exactly (the nearest centroid, "
           "then every centroid within that face's distance plus the largest centroid-to-corner "
           "radius); `mismatches` counts answers that differ from Embree's.", "",
           "| mesh | points | faces | Embree build (ms) | Embree query (µs) | Embree bytes | "
           "nanoflann build (ms) | nanoflann query (µs) | nanoflann bytes | candidates | "
           "mismatches |",
           "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in runs:
        for key, label in (("locator", "box"), ("locator_near", "near")):
            loc = r[key]
            e, k = loc["embree"], loc["nanoflann"]
            out.append(f"| {r['mesh']} | {label} | {r['faces']} | {fmt(e['build_ms'])} | "
                       f"{fmt(e['query_us'])} | {e['bytes']} | {fmt(k['build_ms'])} | "
                       f"{fmt(k['query_us'])} | {k['bytes']} | {fmt(k['mean_candidates'])} | "
                       f"{loc['mismatches']} |")
    out += ["", "Prepare beside the locator's share of it (built in prepare, counted in "
            "bytesHeld):", "",
            "| mesh | prepare (ms) | locator (ms) | bytes held |", "|---|---:|---:|---:|"]
    for r in runs:
        out.append(f"| {r['mesh']} | {fmt(r['prepare_ms'])} | {fmt(r['locator_ms'])} | "
                   f"{r['bytes_held']} |")
    return out


def main():
    a, runs = block_args()
    body = block_header(a.machine, a.command) + tables(runs) + locators(runs)
    replace_block(a.doc, "nearest-results", "\n".join(body))


if __name__ == "__main__":
    main()
