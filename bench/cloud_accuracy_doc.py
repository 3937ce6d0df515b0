#!/usr/bin/env python3
"""Compares the cloud distances bench_cloud_accuracy (and gc_cloud) wrote with
CGAL's exact ones, and writes the cloud-accuracy block of docs/point-clouds.md.

usage: cloud_accuracy_doc.py DIR --runs RUNS.jsonl [--peer PEER.jsonl]
                             --machine MACHINE.md --command CMD [--doc docs/point-clouds.md]
                             [--json OUT.json]

DIR holds one folder per case (<mesh>-clean, <mesh>-noise-<seed> for each
noise seed) with exact_<k>.txt and one <method>_<k>.txt per method and
source; a noisy error is the mean over the seeds. Mean relative error: the mean
over sources of the mean of |d - e| / e over the points whose exact distance
is finite and positive (the source and other components left out), the
definition tests/cgal/exact_geodesics.cpp's compareDistances uses. A point
with a finite exact distance and a non-finite answer (or the reverse, a
finite answer off the source's component), or any NaN, counts as a mismatch.
"""
import argparse
import json
import math
import pathlib

from gendoc import replace_block

METHODS = ("heatgeo", "gc", "mesh", "cut")


def read(path):
    return [float(x) for x in path.read_text().split()]


def stats(case_dir, method):
    """Mean relative error over the sources and the mismatch count, or None."""
    k, means, mismatches = 0, [], 0
    while (case_dir / f"exact_{k}.txt").exists():
        f = case_dir / f"{method}_{k}.txt"
        if not f.exists():
            return None
        exact, got = read(case_dir / f"exact_{k}.txt"), read(f)
        if len(exact) != len(got):
            raise SystemExit(f"{f}: {len(got)} values for {len(exact)} points")
        total, count = 0.0, 0
        for e, d in zip(exact, got):
            if math.isnan(d) or math.isfinite(e) != math.isfinite(d):
                mismatches += 1
                continue
            if math.isfinite(e) and e > 0:
                total += abs(d - e) / e
                count += 1
        means.append(total / count if count else math.nan)
        k += 1
    if not means:
        return None
    return {"mean_relative": sum(means) / len(means), "mismatched": mismatches}


def mean_stats(case_dirs, method):
    """stats() averaged over several cases (noise seeds): mean of the means,
    sum of the mismatches; None if any case lacks the method."""
    all_stats = [stats(d, method) for d in case_dirs]
    if not all_stats or any(s is None for s in all_stats):
        return None
    return {"mean_relative": sum(s["mean_relative"] for s in all_stats) / len(all_stats),
            "mismatched": sum(s["mismatched"] for s in all_stats)}


def pct(s):
    return "–" if s is None else f"{100 * s['mean_relative']:.2f}%"


def mism(s):
    return "–" if s is None else str(s["mismatched"])


def cut_off(s):
    return f" ({s['mismatched']} mismatched)" if s and s["mismatched"] else ""


def ratio(noisy, clean):
    if noisy is None or clean is None or clean["mean_relative"] == 0:
        return "–"
    return f"{noisy['mean_relative'] / clean['mean_relative']:.2f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--runs", required=True)
    ap.add_argument("--peer")
    ap.add_argument("--machine", required=True)
    ap.add_argument("--command", required=True)
    ap.add_argument("--doc", default=str(pathlib.Path(__file__).parent.parent / "docs/point-clouds.md"))
    ap.add_argument("--json")
    a = ap.parse_args()
    root = pathlib.Path(a.dir)
    runs = [json.loads(line) for line in open(a.runs) if line.strip()]
    peer = {}
    if a.peer and pathlib.Path(a.peer).exists():
        for line in open(a.peer):
            if line.strip():
                r = json.loads(line)
                peer[pathlib.Path(r["case"]).name] = r
    meshes = []
    for r in runs:
        if not r["noisy"]:
            meshes.append(r)
    by_case = {r["case"]: r for r in runs}
    rows, out = [], []
    for r in meshes:
        stem = r["case"][: -len("-clean")]
        clean = root / f"{stem}-clean"
        noisy = sorted(root.glob(f"{stem}-noise-*"))
        row = {"mesh": r["mesh"], "points": r["points"]}
        for m in METHODS:
            # A peer's files count only with its run's record (a stale one
            # from older clouds is removed by cloud_accuracy.sh).
            use = m != "gc" or f"{stem}-clean" in peer
            row[m] = stats(clean, m) if use else None
            if m not in ("mesh", "cut"):
                row[m + "_noise"] = mean_stats(noisy, m) if use else None
        row["prepare_ms"] = {"heatgeo": r["prepare_ms"],
                             "gc": peer.get(f"{stem}-clean", {}).get("prepare_ms")}
        row["noise_sigma"] = by_case[noisy[0].name]["noise_sigma"]
        row["noise_seeds"] = len(noisy)
        row["shortcuts"] = r.get("shortcuts")
        rows.append(row)
        out.append(f"| {r['mesh']} | {r['points']} | {pct(row['mesh'])} | {pct(row['heatgeo'])} | "
                   f"{pct(row['heatgeo_noise'])} | {ratio(row['heatgeo_noise'], row['heatgeo'])} | "
                   f"{pct(row['gc'])} | {pct(row['gc_noise'])} | "
                   f"{ratio(row['gc_noise'], row['gc'])} | {mism(row['heatgeo'])} | "
                   f"{mism(row['gc'])} | {row['shortcuts'] if row['shortcuts'] is not None else '–'} | "
                   f"{pct(row['cut'])}{cut_off(row['cut'])} |")
    sources = runs[0]["sources"] if runs else 0
    seeds = rows[0]["noise_seeds"] if rows else 0
    body = [
        "Machine:", "", open(a.machine).read().strip(), "", "Command:", "", "```sh", a.command,
        "```", "",
        f"Mean relative error against CGAL's exact geodesics on the mesh whose vertices the cloud "
        f"is, {sources} sources spread in vertex order; `noise`: Gaussian noise of 0.1 × the mean "
        "nearest-neighbour spacing added to every coordinate (the truth stays the mesh's), "
        f"the mean over {seeds} draws of it; `×`: noisy over clean. `mesh`: heatgeo's default on the mesh itself. `gc`: "
        "geometry-central's PointCloudHeatSolver (k = 30, t = h²) on the same points and "
        "sources" + ("" if peer else " (not run: bench/clouds-peer.sh)") + ". `mismatched`: "
        "points whose answer is finite where the exact distance is not (another component "
        "reached through the cloud) or the reverse, summed over the sources. `shortcuts`: "
        "edges of the cloud's local triangulations whose ends are more than 5 times farther "
        "apart along the mesh's edges than in space (parts of the surface closer than the "
        "cloud can tell apart); `cut`: the clean cloud with the faces on those edges taken "
        "out, which only the mesh can tell (points it cuts off count as mismatched, not in "
        "the mean).", "",
        "| mesh | points | mesh | heatgeo cloud | heatgeo + noise | × | gc cloud | gc + noise | × "
        "| mismatched heatgeo | mismatched gc | shortcuts | cut |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ] + out
    replace_block(a.doc, "cloud-accuracy", "\n".join(body))
    if a.json:
        pathlib.Path(a.json).write_text(json.dumps(rows, indent=1) + "\n")
    for line in out:
        print(line)


if __name__ == "__main__":
    main()
