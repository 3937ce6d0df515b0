"""heatgeo distance --method exact on a generated flat grid: every distance
is the Euclidean one from the source (the grid is flat and convex); a bad
--method is refused."""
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
print("1 passed, 0 failed")
sys.exit(0)
