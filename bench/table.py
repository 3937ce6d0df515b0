#!/usr/bin/env python3
"""Markdown tables from bench_core's JSON lines (bench/run.sh writes them).

usage: table.py core.jsonl [core-variants.jsonl]
"""
import json
import sys


def load(path):
    try:
        with open(path) as f:
            return [json.loads(line) for line in f if line.strip()]
    except FileNotFoundError:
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


def factor_kind(h):
    return ("supernodal" if h["supernodal"] else "simplicial") + "/" + ("METIS" if h["metis"] else "AMD")


def idt_cell(h):
    if h.get("laplacian", "cotan") != "idt":
        return "cotan"
    return f"{fmt(h['flips'])} ({fmt(h['intrinsic_ms'])})"


def main_table(rows):
    out = [
        "| mesh | vertices | load ms | heatgeo prepare ms (factor) | iDT flips (ms) | held MB | query ms | batch 16 ms/set"
        " | batch 64 ms/set | CGAL prepare ms | CGAL query ms | prepare CGAL/heatgeo"
        " | query CGAL/heatgeo (batched) | error heatgeo / CGAL |",
        "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in sorted(rows, key=lambda r: r["vertices"]):
        h = r["heatgeo"]
        c = r.get("cgal")
        a = r.get("accuracy")
        cgal_cols = ["skipped", "skipped", "–", "–"]
        if c:
            batched = r.get("ratio_query_cgal_over_heatgeo_batched")
            cgal_cols = [
                fmt(c["prepare_ms"]),
                fmt(c["query_ms"]),
                fmt(r["ratio_prepare_cgal_over_heatgeo"], 2) + "×",
                fmt(r["ratio_query_cgal_over_heatgeo"], 2) + "×"
                + (f" ({fmt(batched, 2)}×)" if batched is not None else ""),
            ]
        err = "not run"
        if a:
            err = f"{pct(a['heatgeo_mean_relative_error'])} / {pct(a['cgal_mean_relative_error'])}"
        out.append("| " + " | ".join([
            r["mesh"], fmt(r["vertices"]), fmt(r["load_ms"]),
            f"{fmt(h['prepare_ms'])} ({factor_kind(h)})", idt_cell(h), fmt(h["bytes_held"] / 2**20),
            fmt(h["query_ms"]), fmt(h.get("batch16_ms_per_set")), fmt(h.get("batch64_ms_per_set")),
            *cgal_cols, err]) + " |")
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


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    rows = load(sys.argv[1])
    print(main_table(rows))
    variants = load(sys.argv[2]) if len(sys.argv) > 2 else []
    if variants:
        print()
        print(variants_table(variants))


if __name__ == "__main__":
    main()
