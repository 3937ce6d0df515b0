#!/usr/bin/env python3
"""Markdown tables from bench_core's JSON lines (bench/run.sh writes them).

usage: table.py core.jsonl [core-variants.jsonl]
                [--doc docs/benchmarks.md --machine machine.md --command CMD]
                [--readme README.md]

Prints the tables. With --doc, writes the whole generated page (the machine
description, the command, the tables); with --readme, rewrites the README's
headline block (<!-- headline:begin --> ... <!-- headline:end -->) from the
same rows.
"""
import argparse
import json
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import gendoc  # noqa: E402


def load(path):
    try:
        with open(path) as f:
            return [json.loads(line) for line in f if line.strip()]
    except (FileNotFoundError, TypeError):
        return []


def fmt(x, digits=3):
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return f"{x:,}"
    if x >= 100:
        return f"{x:,.0f}"
    return f"{x:.{digits}g}"


def pct(x):
    return "–" if x is None else f"{100 * x:.2f}%"


def ratio(x):
    return "–" if x is None else fmt(x, 2) + "×"


def factor_kind(h):
    return ("supernodal" if h["supernodal"] else "simplicial") + "/" + ("METIS" if h["metis"] else "AMD")


def idt_cell(h):
    if h.get("laplacian", "cotan") != "idt":
        return "cotan"
    return f"{fmt(h['flips'])} ({fmt(h['intrinsic_ms'])})"


def error_cell(r):
    a = r.get("accuracy")
    if not a:
        return "not run"
    return f"{pct(a['heatgeo_mean_relative_error'])} / {pct(a['cgal_mean_relative_error'])}"


def main_table(rows):
    out = [
        "| mesh | vertices | load ms | heatgeo prepare ms (factor) | iDT flips (ms) | held MiB | query ms | batch 16 ms/set"
        " | batch 64 ms/set | CGAL prepare ms | CGAL query ms | prepare CGAL/heatgeo"
        " | query CGAL/heatgeo (batched) | error heatgeo / CGAL |",
        "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in sorted(rows, key=lambda r: r["vertices"]):
        h = r["heatgeo"]
        c = r.get("cgal")
        cgal_cols = ["skipped", "skipped", "–", "–"]
        if c:
            batched = r.get("ratio_query_cgal_over_heatgeo_batched")
            cgal_cols = [
                fmt(c["prepare_ms"]),
                fmt(c["query_ms"]),
                ratio(r["ratio_prepare_cgal_over_heatgeo"]),
                ratio(r["ratio_query_cgal_over_heatgeo"])
                + (f" ({ratio(batched)})" if batched is not None else ""),
            ]
        out.append("| " + " | ".join([
            r["mesh"], fmt(r["vertices"]), fmt(r["load_ms"]),
            f"{fmt(h['prepare_ms'])} ({factor_kind(h)})", idt_cell(h), fmt(h["bytes_held"] / 2**20),
            fmt(h["query_ms"]), fmt(h.get("batch16_ms_per_set")), fmt(h.get("batch64_ms_per_set")),
            *cgal_cols, error_cell(r)]) + " |")
    return "\n".join(out)


def variants_table(rows):
    combos = [("simplicial", "amd", "idt"), ("simplicial", "metis", "idt"),
              ("supernodal", "amd", "idt"), ("supernodal", "metis", "idt"), ("auto", "auto", "cotan")]
    by_mesh = {}
    for r in rows:
        key = (r["method"], r["ordering"], r["heatgeo"].get("laplacian", "cotan"))
        by_mesh.setdefault((r["vertices"], r["mesh"]), {})[key] = r
    names = [f"{m}/{o.upper()}" if l == "idt" else "cotan, auto" for m, o, l in combos]
    out = ["| mesh | vertices | " + " | ".join(names) + " |", "|---|---:|" + "---:|" * len(combos)]
    for (n, mesh), v in sorted(by_mesh.items()):
        cells = []
        for combo in combos:
            r = v.get(combo)
            cells.append("–" if r is None else
                         f"{fmt(r['heatgeo']['prepare_ms'])} ({fmt(r['heatgeo']['query_ms'])})")
        out.append(f"| {mesh} | {fmt(n)} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def headline_table(rows):
    """The README's one table: heatgeo against CGAL Heat_method_3, per mesh size."""
    out = [
        "| mesh | vertices | prepare ms heatgeo / CGAL | prepare speed-up | query ms heatgeo / CGAL"
        " | query speed-up (batched) | batch of 64, ms per set | mean rel. error heatgeo / CGAL |",
        "|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in sorted(rows, key=lambda r: r["vertices"]):
        h, c = r["heatgeo"], r.get("cgal")
        if c:
            prep = f"{fmt(h['prepare_ms'])} / {fmt(c['prepare_ms'])}"
            prep_speed = ratio(r["ratio_prepare_cgal_over_heatgeo"])
            query = f"{fmt(h['query_ms'])} / {fmt(c['query_ms'])}"
            batched = r.get("ratio_query_cgal_over_heatgeo_batched")
            speed = ratio(r["ratio_query_cgal_over_heatgeo"]) + (
                f" ({ratio(batched)})" if batched is not None else "")
        else:
            prep = f"{fmt(h['prepare_ms'])} / not run"
            query = f"{fmt(h['query_ms'])} / not run"
            prep_speed = speed = "–"
        out.append("| " + " | ".join([
            r["mesh"], fmt(r["vertices"]), prep, prep_speed, query, speed,
            fmt(h.get("batch64_ms_per_set")), error_cell(r)]) + " |")
    return "\n".join(out)


def machine_summary(machine):
    """The CPU and date of machine.py's list, for the README's one-line credit."""
    fields = dict(l[2:].split(": ", 1) for l in machine.splitlines() if l.startswith("- ") and ": " in l)
    return ", on ".join(v for v in (fields.get("CPU"), fields.get("Date")) if v) or "an undescribed machine"


INTRO = """
heatgeo against CGAL 5.5's `Heat_method_3` (Direct mode, the same time step
t = h²), measured in the same process, mesh by mesh, by `bench_core`. The
meshes are the libcgal-demo elephant (2.8k vertices) and fandisk (6.5k),
subdivided 1-to-4 by `bench_subdivide` up to 711k and 1.66M vertices.

- **prepare**: `HeatSolver::prepare` (intrinsic Delaunay flips, operators,
  symbolic and numeric factorizations); for CGAL, its constructor, which
  builds and factors both systems (Eigen `SimplicialLDLT`) and solves once.
  Up to `PREPARE_REPS_MAX_VERTICES` the median of `PREPARE_REPS` prepares of
  each, heatgeo's and CGAL's alternating; one above.
- **query**: the median over `QUERIES` random single-vertex sources after one
  warm-up; for CGAL, `clear_sources` + `add_source` +
  `estimate_geodesic_distances`, its cost for a new source set.
- **batch k**: `distanceBatch` with k single-source sets, time per set. CGAL
  has no batched solve: the batched ratio divides CGAL's single-query time by
  heatgeo's per-set time in a batch of 64.
- **held**: `HeatSolver::bytesHeld()` in MiB.
- **error**: mean relative error against CGAL's exact geodesics
  (`Surface_mesh_shortest_path`) from one random source, up to
  `EXACT_MAX_VERTICES` (the exact method's time and memory grow about as n²).
- CGAL's heat method is skipped above `CGAL_MAX_VERTICES`, where its
  constructor does not finish in reasonable time.

The variants table (when run) gives prepare ms (query ms) for each
factorization and ordering with the default intrinsic Delaunay Laplacian, and
for the cotan Laplacian with the engine's own choice. See
[performance.md](performance.md) for what the columns say about the design.
"""


def memory_line(rows):
    """What a replica needs per million vertices, from the held column."""
    per = [(r["heatgeo"]["bytes_held"] / 2**20) / (r["vertices"] / 1e6)
           for r in rows if r["vertices"] >= 100000]
    if not per:
        return ""
    return (f"Held per million vertices (meshes from 100k vertices): "
            f"{min(per):,.0f} to {max(per):,.0f} MiB.")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("core")
    ap.add_argument("variants", nargs="?")
    ap.add_argument("--doc", help="write the generated page here")
    ap.add_argument("--machine", help="machine.py's description (a file)")
    ap.add_argument("--command", default="bench/run.sh", help="the command that produced the data")
    ap.add_argument("--readme", help="rewrite this file's headline block")
    args = ap.parse_args()
    rows = load(args.core)
    if not rows:
        sys.exit(f"{args.core}: no benchmark rows")
    variants = load(args.variants)
    tables = main_table(rows) + "\n\n" + memory_line(rows)
    if variants:
        tables += "\n\nPrepare ms (query ms) by factorization and ordering:\n\n" + variants_table(variants)
    print(tables)
    machine = pathlib.Path(args.machine).read_text() if args.machine else "- not recorded"
    if args.doc:
        gendoc.write(args.doc, gendoc.page("Benchmarks: heatgeo against CGAL", machine, args.command,
                                           INTRO, "## Results\n\n" + tables))
    if args.readme:
        gendoc.replace_block(args.readme, "headline", "\n".join([
            headline_table(rows), "",
            f"Measured on {machine_summary(machine)}, by `{args.command}`. "
            "The whole machine, every column and the factorization variants: "
            "[docs/benchmarks.md](docs/benchmarks.md).",
        ]))


if __name__ == "__main__":
    main()
