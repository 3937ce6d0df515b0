#!/usr/bin/env python3
"""Markdown table of bench_exact's JSON lines: heatgeo's exact geodesics
against CGAL's Surface_mesh_shortest_path (time, memory, agreement)."""
import json
import sys


def mib(b):
    return f"{b / 2**20:.1f}"


def main():
    rows = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
    print("## Exact geodesics against CGAL's exact method\n")
    print("One source vertex; medians over the runs; the same process, mesh and source. "
          "heatgeo's memory is its prepared arrays plus the query's peak (window queue, "
          "edge records, distances); CGAL's is the heap growth while its mesh and sequence "
          "tree are held.\n")
    print("| mesh | vertices | runs | heatgeo ms | CGAL ms | speedup | heatgeo MiB | CGAL MiB "
          "| largest relative difference |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        ours_mib = mib(r["heatgeo_bytes_held"] + r["heatgeo_query_peak_bytes"])
        print(f"| {r['mesh'].rsplit('/', 1)[-1]} | {r['vertices']} | {r['runs']} "
              f"| {r['heatgeo_exact_ms']:.1f} | {r['cgal_exact_ms']:.1f} | {r['speedup']:.1f}x "
              f"| {ours_mib} | {mib(r['cgal_bytes'])} | {r['max_relative_difference']:.1e} |")
    print()


if __name__ == "__main__":
    main()
