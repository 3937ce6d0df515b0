#!/usr/bin/env python3
"""Turns bench_paths' JSON lines into the measured block of docs/paths.md.

usage: paths_doc.py RESULTS.jsonl --machine MACHINE.md --command CMD --doc docs/paths.md
"""

from gendoc import block_args, block_header, replace_block


def fmt(x, digits=3):
    return f"{x:.{digits}g}" if abs(x) < 1000 else f"{x:.0f}"


def table(runs):
    out = ["| mesh | vertices | targets | query (ms) | topology (ms) | tracing (ms) | "
           "per target (ms) | cached total (ms) | uncached total (ms) | cached / uncached |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in runs:
        out.append(f"| {r['mesh']} | {r['vertices']} | {r['targets']} | {fmt(r['query_ms'])} | "
                   f"{fmt(r['topology_ms'])} | {fmt(r['trace_ms'])} | "
                   f"{fmt(r['trace_ms'] / r['targets'])} | {fmt(r['cached_ms'])} | "
                   f"{fmt(r['uncached_ms'])} | {r['cached_ms'] / r['uncached_ms']:.2f} |")
    out += ["", "The cached topology's size (counted in the solver's bytesHeld once built):", "",
            "| mesh | vertices | bytes |", "|---|---:|---:|"]
    seen = set()
    for r in runs:
        if r["mesh"] not in seen:
            seen.add(r["mesh"])
            out.append(f"| {r['mesh']} | {r['vertices']} | {r['tracer_bytes']} |")
    return out


def main():
    a, runs = block_args()
    threads = sorted({r["threads"] for r in runs})
    reps = sorted({r["reps"] for r in runs})
    body = block_header(a.machine, a.command) + [
        f"Threads: {', '.join(map(str, threads))}; medians of {', '.join(map(str, reps))} "
        "repetitions, each from a random source to random target vertices.", ""] + table(runs)
    replace_block(a.doc, "paths-results", "\n".join(body))


if __name__ == "__main__":
    main()
