#!/usr/bin/env python3
"""Turns bench_clouds' JSON lines into the generated block of docs/point-clouds.md.

usage: clouds_doc.py RESULTS.jsonl --machine MACHINE.md --command CMD
                     --config server/include/heatgeo/server/config.h --doc docs/point-clouds.md

The cache budget is read from the server's own default (cache_mb in config.h),
so the check follows the code.
"""
import re

from gendoc import block_args, block_header, replace_block


def fmt(x, digits=3):
    return "–" if x is None else f"{x:.{digits}g}" if abs(x) < 1000 else f"{x:.0f}"


def mib(b):
    return f"{b / 2**20:.0f}"


def default_budget_mib(config):
    m = re.search(r"std::size_t\s+cache_mb\s*=\s*(\d+)\s*;", open(config).read())
    if not m:
        raise SystemExit(f"{config}: no cache_mb default")
    return int(m.group(1))


def body(runs, budget):
    out = ["Per input: the mesh, then its vertices alone as a cloud; prepare times are "
           "medians of `reps` (PrepareOptions defaults, 2 threads), bytes held are "
           "HeatSolver::bytesHeld, what the server's cache budgets by. The default budget "
           f"(`--cache-mb`) is {budget} MiB.", "",
           "| input | points | reps | mesh prepare (s) | cloud prepare (s) | cloud / mesh | "
           "mesh MiB | cloud MiB | cloud / mesh | cloud share of the budget |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in runs:
        share = r["cloud_bytes_held"] / (budget * 2**20)
        out.append(
            f"| {r['mesh']} | {r['vertices']} | {r['reps']} | {fmt(r['mesh_prepare_ms'] / 1e3)} | "
            f"{fmt(r['cloud_prepare_ms'] / 1e3)} | "
            f"{r['cloud_prepare_ms'] / r['mesh_prepare_ms']:.2f} | {mib(r['mesh_bytes_held'])} | "
            f"{mib(r['cloud_bytes_held'])} | "
            f"{r['cloud_bytes_held'] / r['mesh_bytes_held']:.2f} | {share:.0%} |")
    out += ["", "Where a cloud's prepare goes (seconds; `triangulation` is the local "
            "triangulations alone, timed apart, `flips` the tufted cover and its intrinsic "
            "Delaunay flips, `analysis` the systems' assembly beside the fill-reducing "
            "ordering, `factor` the Cholesky factorizations, `merged` the share of the "
            "cover's faces merged into a congruent copy); the upload's report alone (it "
            "triangulates on one thread) and given the triangulation; and an upload's "
            "report and prepare with the cloud triangulated twice and once (shared):", "",
           "| input | soup faces | merged | triangulation | flips | analysis | factor | "
           "report alone | report, shared | upload, twice | upload, once |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in runs:
        merged = r["cloud_merged_faces"] / (2 * r["cloud_soup_faces"])
        out.append(
            f"| {r['mesh']} | {r['cloud_soup_faces']} | {merged:.0%} | "
            f"{fmt(r['cloud_triangulate_ms'] / 1e3)} | "
            f"{fmt(r['cloud_intrinsic_ms'] / 1e3)} | {fmt(r['cloud_analyze_ms'] / 1e3)} | "
            f"{fmt(r['cloud_factor_ms'] / 1e3)} | {fmt(r['cloud_report_ms'] / 1e3)} | "
            f"{fmt(r['cloud_report_given_ms'] / 1e3)} | {fmt(r['upload_twice_ms'] / 1e3)} | "
            f"{fmt(r['upload_once_ms'] / 1e3)} |")
    return out


def main():
    a, runs = block_args(("--config", None), ("--note", ""))
    text = block_header(a.machine, a.command, a.note) + body(runs, default_budget_mib(a.config))
    replace_block(a.doc, "clouds-scale", "\n".join(text))


if __name__ == "__main__":
    main()
