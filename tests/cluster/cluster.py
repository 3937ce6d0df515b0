"""A heatgeo cluster on one machine for the tests and the benchmark: nginx
with docker/nginx.conf on a loopback port in front of N heatgeo-server
replicas sharing one data directory. Uses tests/server/harness.py for the
replicas and for talking HTTP."""

import os
import pathlib
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "server"))
from harness import SOURCE_DIR, Server, free_port  # noqa: E402

NGINX_CONF = SOURCE_DIR / "docker" / "nginx.conf"
NGINX_BIN = shutil.which("nginx") or "/usr/sbin/nginx"
NGINX_REPLICAS_CONF = SOURCE_DIR / "docker" / "nginx-replicas.conf"
RING_PORT = re.compile(r"\b808([1-3])\b")
REPLICA_LINE = re.compile(r"^(\s*)808(\d) heatgeo-(\d+):8080;", re.M)
LISTEN_LINE = re.compile(r"^(\s*)listen 8080;", re.M)


def render_nginx_conf(listen_port, replica_ports, ring_ports=(18081, 18082, 18083)):
    """(nginx.conf, replicas.conf): docker/nginx.conf with `listen 8080` and
    its three ring ports 8081..8083 moved to the given loopback ports, and
    docker/nginx-replicas.conf with the same ring ports relaying to the
    replicas on loopback. It fails loudly if the files no longer have exactly
    those lines. With fewer than three replicas, the missing ones repeat the
    last port."""
    text = NGINX_CONF.read_text()
    ports = list(replica_ports) + [replica_ports[-1]] * (3 - len(replica_ports))
    text, n = RING_PORT.subn(lambda m: str(ring_ports[int(m.group(1)) - 1]), text)
    if n != 6:
        raise AssertionError(f"docker/nginx.conf names the ring ports {n} times, expected 6")
    text, n = LISTEN_LINE.subn(rf"\g<1>listen 127.0.0.1:{listen_port};", text)
    if n != 1:
        raise AssertionError("docker/nginx.conf must have exactly one `listen 8080;`")
    replicas = NGINX_REPLICAS_CONF.read_text()
    lines = REPLICA_LINE.findall(replicas)
    if [(r, n) for _, r, n in lines] != [("1", "1"), ("2", "2"), ("3", "3")]:
        raise AssertionError(f"docker/nginx-replicas.conf maps {lines}, expected 8081..8083 to heatgeo-1..3")
    replicas = REPLICA_LINE.sub(
        lambda m: f"{m.group(1)}{ring_ports[int(m.group(2)) - 1]} 127.0.0.1:{ports[int(m.group(3)) - 1]};",
        replicas)
    return text, replicas


class Nginx:
    """Debian's nginx in the foreground, as the current user, everything in a
    temporary prefix directory."""

    def __init__(self, listen_port, replica_ports):
        self.port = listen_port
        self.prefix = pathlib.Path(tempfile.mkdtemp(prefix="heatgeo-nginx-"))
        # Workers run as `nobody` when the test runs as root: let them in.
        os.chmod(self.prefix, 0o755)
        (self.prefix / "temp").mkdir()
        self.conf = self.prefix / "nginx.conf"
        conf, replicas = render_nginx_conf(listen_port, replica_ports,
                                           [free_port() for _ in range(3)])
        self.conf.write_text(conf)
        (self.prefix / "replicas.conf").write_text(replicas)
        self.log_path = self.prefix / "nginx.log"
        self.proc = None
        self.tls_ca = None  # plain HTTP (the harness's client asks)

    def command(self, *extra):
        return [NGINX_BIN, "-p", str(self.prefix) + "/", "-c", str(self.conf), "-e", "stderr", *extra]

    def check(self):
        """`nginx -t` on the rendered configuration: (returncode, output)."""
        r = subprocess.run(self.command("-t"), capture_output=True, text=True)
        return r.returncode, r.stdout + r.stderr

    def start(self, timeout=10):
        self.log = open(self.log_path, "ab")
        self.proc = subprocess.Popen(self.command(), stdout=self.log, stderr=subprocess.STDOUT)
        deadline = time.time() + timeout
        while time.time() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"nginx exited with {self.proc.returncode}: {self.read_log()}")
            try:
                socket.create_connection(("127.0.0.1", self.port), timeout=1).close()
                return self
            except OSError:
                time.sleep(0.05)
        raise RuntimeError("nginx did not start: " + self.read_log())

    def read_log(self):
        try:
            return self.log_path.read_text(errors="replace")[-4000:]
        except OSError:
            return ""

    def stop(self):
        if self.proc is not None:
            self.proc.send_signal(signal.SIGTERM)  # fast shutdown: master and workers
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
            self.proc = None
            self.log.close()

    def cleanup(self):
        self.stop()
        shutil.rmtree(self.prefix, ignore_errors=True)

    # HTTP through the balancer, with the harness's client.
    connection = Server.connection
    request = Server.request
    upload = Server.upload
    distance = Server.distance

    @property
    def url(self):
        return f"http://127.0.0.1:{self.port}"


class Cluster:
    """nginx plus `n` replicas named heatgeo-1..n sharing one data directory,
    every replica with --balancer-url pointing at that nginx."""

    def __init__(self, n=3, extra_args=()):
        self.tmp = pathlib.Path(tempfile.mkdtemp(prefix="heatgeo-cluster-"))
        self.data_dir = self.tmp / "data"
        self.data_dir.mkdir()
        balancer_port = free_port()
        self.replicas = []
        for i in range(n):
            name = f"heatgeo-{i + 1}"
            r = Server("--replica-name", name, "--balancer-url", f"http://127.0.0.1:{balancer_port}",
                       *extra_args, data_dir=self.data_dir, port=free_port())
            r.name = name
            r.log_path = self.tmp / f"{name}.log"
            self.replicas.append(r)
        self.nginx = Nginx(balancer_port, [r.fixed_port for r in self.replicas])

    def start(self):
        try:
            for r in self.replicas:
                r.start()
            self.nginx.start()
        except BaseException:
            self.cleanup()
            raise
        return self

    def replica(self, name):
        return next(r for r in self.replicas if r.name == name)

    def logs(self):
        out = [f"--- nginx\n{self.nginx.read_log()}"]
        out += [f"--- {r.name}\n{r.read_log()}" for r in self.replicas]
        return "\n".join(out)

    def cleanup(self):
        for r in self.replicas:
            if r.proc is not None:
                r.stop()
        self.nginx.cleanup()
        if not os.environ.get("HEATGEO_KEEP_LOGS"):
            shutil.rmtree(self.tmp, ignore_errors=True)

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        if exc[0] is not None:
            print(self.logs(), file=sys.stderr)
        self.cleanup()
