"""heatgeo distance --method exact on a generated flat grid: every distance
is the Euclidean one from the source (the grid is flat and convex); a bad
--method is refused. The default, --method auto, on 25 sharp open cones
(tests/core/exact_meshes.h: the heat method misses their distances, so
prepare's check fails): distance and table give the chords of the unfolded
cones, --method heat does not."""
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

    # As test::sharpCones: cone k's apex over 24 rim vertices on a unit circle.
    count, sides = 25, 72
    def height(k):
        return 8 + 4 * k / count
    def chord(k, i, j):  # between rim vertices i and j of cone k, unfolded
        slant = math.hypot(height(k), 1)
        beta = 2 * math.asin(math.sin(math.pi / sides) / slant)
        m = min(abs(i - j), sides - abs(i - j))
        return 2 * slant * math.sin(m * beta / 2)
    cones = os.path.join(tmp, "cones.off")
    with open(cones, "w") as f:
        f.write(f"OFF\n{count * (sides + 1)} {count * sides} 0\n")
        for k in range(count):
            f.write(f"{5.0 * k} 0 {height(k)}\n")
            for i in range(sides):
                a = 2 * math.pi * i / sides
                f.write(f"{5.0 * k + math.cos(a)} {math.sin(a)} 0\n")
        for k in range(count):
            apex = (sides + 1) * k
            f.write("".join(f"3 {apex} {apex + 1 + i} {apex + 1 + (i + 1) % sides}\n"
                            for i in range(sides)))
    def run(*args):
        return subprocess.run([cli, *args], check=True, capture_output=True, text=True).stdout
    k = 10
    rim = (sides + 1) * k + 1
    auto = run("distance", cones, "--source", str(rim)).split()
    worst = max(abs(float(auto[rim + i]) - chord(k, 0, i)) for i in range(sides))
    assert worst < 1e-9, (worst, auto[rim:rim + sides])
    assert auto[0] == "inf", auto[0]
    heat = run("distance", cones, "--source", str(rim), "--method", "heat").split()
    miss = max(abs(float(heat[rim + i]) - chord(k, 0, i)) / chord(k, 0, i) for i in range(1, sides))
    assert miss > 0.05, heat[rim:rim + sides]
    table = run("table", cones, "--source", str(rim + 3), "--target", str(rim + 40))
    assert abs(json.loads(table)["distances"][0][0] - chord(k, 3, 40)) < 1e-9, table
print("2 passed, 0 failed")
sys.exit(0)
