"""heatgeo distance --method exact on a generated flat grid: every distance
is the Euclidean one from the source (the grid is flat and convex); a bad
--method is refused. The default, --method auto, on 400 separate triangles
(whose heat distances miss the side lengths, so prepare's check fails):
distance and table give the side lengths, --method heat does not."""
import json
import math
import os
import subprocess
import sys
import tempfile

cli = os.environ["HEATGEO_CLI_BIN"]
with tempfile.TemporaryDirectory() as tmp:
    mesh = os.path.join(tmp, "grid.off")
    subprocess.run([cli, "generate", "grid", "--level", "2", "--out", mesh], check=True,
                   capture_output=True)
    with open(mesh) as f:
        lines = f.read().split("\n")
    n = int(lines[1].split()[0])
    points = [tuple(map(float, lines[2 + i].split())) for i in range(n)]
    out = subprocess.run([cli, "distance", mesh, "--source", "5", "--method", "exact"],
                         check=True, capture_output=True, text=True).stdout.split()
    assert len(out) == n, (len(out), n)
    worst = max(abs(float(d) - math.dist(p, points[5])) for d, p in zip(out, points))
    assert worst < 1e-12, worst
    bad = subprocess.run([cli, "distance", mesh, "--source", "5", "--method", "fast"],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "method" in bad.stderr, bad

    tris = os.path.join(tmp, "tris.off")
    with open(tris, "w") as f:
        f.write(f"OFF\n1200 400 0\n")
        for k in range(400):
            x, leg = 10.0 * k, 1 + k / 400
            f.write(f"{x} 0 0\n{x + 1} 0 0\n{x} {leg} 0\n")
        f.write("".join(f"3 {3 * k} {3 * k + 1} {3 * k + 2}\n" for k in range(400)))
    def run(*args):
        return subprocess.run([cli, *args], check=True, capture_output=True, text=True).stdout
    auto = run("distance", tris, "--source", "300").split()  # legs 1 and 1.25
    assert abs(float(auto[301]) - 1) < 1e-12 and abs(float(auto[302]) - 1.25) < 1e-12, auto[300:303]
    assert auto[0] == "inf", auto[0]
    heat = run("distance", tris, "--source", "300", "--method", "heat").split()
    assert max(abs(float(heat[301]) - 1), abs(float(heat[302]) - 1.25) / 1.25) > 0.01, heat[300:303]
    table = run("table", tris, "--source", "301", "--target", "302")
    assert abs(json.loads(table)["distances"][0][0] - math.hypot(1, 1.25)) < 1e-9, table
print("2 passed, 0 failed")
sys.exit(0)
