"""`heatgeo distance` shows its progress on stderr when stderr is a terminal
(here a pseudo-terminal) and the work outlasts the delay (1 s by default;
HEATGEO_PROGRESS_DELAY=0 here, so that a fast machine draws too), clears the
line at the end, draws nothing for work shorter than the delay, and writes
nothing of it when stderr is not a terminal.
Run: HEATGEO_CLI_BIN=... /usr/bin/python3 test_progress.py"""

import os
import pathlib
import pty
import re
import subprocess
import tempfile
import unittest

CLI_BIN = os.environ.get("HEATGEO_CLI_BIN", "")
PHASES = {"reading", "operators", "intrinsic_triangulation", "analysis", "factorization",
          "solving"}


def run_on_pty(args, delay="0"):
    """Runs `args` with stderr on a pseudo-terminal and the progress delay
    `delay` (seconds; None: the default); returns (exit code, what it wrote
    there)."""
    env = dict(os.environ)
    env.pop("HEATGEO_PROGRESS_DELAY", None)
    if delay is not None:
        env["HEATGEO_PROGRESS_DELAY"] = delay
    master, slave = pty.openpty()
    proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=slave, env=env)
    os.close(slave)
    out = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # EIO: the child closed its end
            break
        if not chunk:
            break
        out += chunk
    os.close(master)
    return proc.wait(), out.decode()


class Progress(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        assert CLI_BIN, "set HEATGEO_CLI_BIN to the heatgeo binary"
        cls.tmp = tempfile.TemporaryDirectory(prefix="heatgeo-cli-")
        cls.mesh = pathlib.Path(cls.tmp.name) / "grid.ply"
        # 263k vertices: seconds to prepare on 2 cores, a phase or more in view.
        subprocess.run([CLI_BIN, "generate", "grid", "--level", "7", "--out", str(cls.mesh)],
                       check=True, capture_output=True)
        cls.tty_out = pathlib.Path(cls.tmp.name) / "tty.txt"
        cls.tty_rc, cls.tty_text = run_on_pty(cls.distance(cls.tty_out))
        cls.pipe_out = pathlib.Path(cls.tmp.name) / "pipe.txt"
        cls.pipe = subprocess.run(cls.distance(cls.pipe_out), capture_output=True)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    @classmethod
    def distance(cls, out):
        return [CLI_BIN, "distance", str(cls.mesh), "--source", "0", "--out", str(out)]

    def test_terminal_shows_phases_on_one_line_then_clears_it(self):
        text = self.tty_text
        self.assertEqual(self.tty_rc, 0, text)
        self.assertNotIn("\n", text)  # one updating line
        shown = set(re.findall(r"heatgeo: ([a-z_]+)", text))
        self.assertTrue(shown, text[-500:])
        self.assertLessEqual(shown, PHASES)
        self.assertRegex(text, r"\d+% \d+\.\d s")
        # Cleared: the last thing written is spaces over the line, then \r.
        self.assertRegex(text, r"\r +\r$")
        self.assertEqual(len(self.tty_out.read_text().splitlines()), 513 * 513)

    def test_short_work_draws_nothing(self):
        # An 81-vertex grid takes milliseconds, far under the default second.
        small = pathlib.Path(self.tmp.name) / "small.off"
        subprocess.run([CLI_BIN, "generate", "grid", "--level", "1", "--out", str(small)],
                       check=True, capture_output=True)
        out = pathlib.Path(self.tmp.name) / "small.txt"
        rc, text = run_on_pty([CLI_BIN, "distance", str(small), "--source", "0", "--out", str(out)],
                              delay=None)
        self.assertEqual(rc, 0, text)
        self.assertEqual(text, "")

    def test_no_terminal_no_progress(self):
        self.assertEqual(self.pipe.returncode, 0, self.pipe.stderr)
        self.assertEqual(self.pipe.stderr, b"")
        # The progress line changes nothing in the results.
        self.assertEqual(self.pipe_out.read_text(), self.tty_out.read_text())


if __name__ == "__main__":
    unittest.main(verbosity=2)
