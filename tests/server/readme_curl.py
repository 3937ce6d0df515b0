"""Runs every ```sh block of README.md's "## HTTP API" section, as one bash
script (set -euo pipefail, curl --fail-with-body), against a fresh server, and
checks what the examples produced. Run: HEATGEO_SERVER_BIN=... /usr/bin/python3 readme_curl.py"""

import os
import re
import subprocess
import sys
import tempfile

from harness import SOURCE_DIR, Server, icosphere, to_off


def readme_blocks():
    text = (SOURCE_DIR / "README.md").read_text()
    section = text.split("\n## HTTP API\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```sh\n(.*?)```", section, re.S)


def main():
    blocks = readme_blocks()
    assert blocks, "no sh examples in the HTTP API section"
    script = "set -euo pipefail\n" + "\n".join(blocks)
    assert script.count("curl ") >= 10, "fewer curl examples than endpoints"
    with Server() as server, tempfile.TemporaryDirectory() as work:
        mesh = icosphere(2)
        with open(os.path.join(work, "mesh.off"), "wb") as f:
            f.write(to_off(mesh))
        env = dict(os.environ, HEATGEO=server.url)
        run = subprocess.run(["bash", "-c", script], cwd=work, env=env, capture_output=True,
                             timeout=60)
        out = run.stdout.decode(errors="replace")
        if run.returncode != 0:
            print(out, run.stderr.decode(errors="replace"), file=sys.stderr)
            sys.exit(f"README examples failed with exit code {run.returncode}")
        for expected in ('"created":true', '"distances":[0,', '"fields":[', '"status":"alive"',
                         '"status":"ready"', "heatgeo_http_requests_total", "openapi: 3.1.0"):
            assert expected in out, f"README example output lacks {expected!r}"
        size = os.path.getsize(os.path.join(work, "distances.f32"))
        assert size == 4 * len(mesh[0]), size
        size = os.path.getsize(os.path.join(work, "geometry.raw"))
        assert size == 24 + 12 * len(mesh[0]) + 12 * len(mesh[1]), size
        # The last example deleted the mesh.
        listed = server.request("GET", "/v1/meshes").json()
        assert listed["count"] == 0, listed
    print(f"README: {script.count('curl ')} curl examples ran")


if __name__ == "__main__":
    main()
