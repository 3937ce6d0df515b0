"""What can be checked of docker/ without a Docker engine (docs/deployment.md,
"What the tests check"): nginx -t on docker/nginx.conf with compose's
replicas.conf, compose.yaml parses and agrees with nginx.conf, the Dockerfile
and the server's real flags, the Dockerfile's build steps are the README's
commands, and its slim runtime installs every package that the built
binary's shared libraries come from. The Kubernetes manifests are checked by
test_k8s_manifests.py.
  HEATGEO_SERVER_BIN=build/server/heatgeo-server /usr/bin/python3 tests/cluster/test_deploy_files.py"""

import pathlib
import re
import subprocess
import tempfile
import unittest

import yaml

from cluster import NGINX_BIN, NGINX_CONF, NGINX_REPLICAS_CONF, Nginx, render_nginx_conf
from harness import SERVER_BIN, SOURCE_DIR

DOCKER = SOURCE_DIR / "docker"
README = (SOURCE_DIR / "README.md").read_text()


def dockerfile_stages():
    """{stage name: {"from": image, "lines": [instruction lines, continuations joined]}}"""
    stages, current = {}, None
    text = re.sub(r"\\\n", " ", (DOCKER / "Dockerfile").read_text())
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        m = re.match(r"FROM (\S+) AS (\S+)$", line)
        if m:
            current = stages.setdefault(m.group(2), {"from": m.group(1), "lines": []})
        else:
            current["lines"].append(re.sub(r"\s+", " ", line))
    return stages


def server_env_vars():
    out = subprocess.run([SERVER_BIN, "--help"], capture_output=True, text=True, check=True).stdout
    return set(re.findall(r"HEATGEO_[A-Z_]+", out))


class NginxConfig(unittest.TestCase):
    def test_nginx_accepts_the_configuration(self):
        nginx = Nginx(18080, [18081, 18082, 18083])
        try:
            rc, output = nginx.check()
            self.assertEqual(rc, 0, output)
            self.assertIn("test is successful", output)
        finally:
            nginx.cleanup()

    def test_compose_configuration_verbatim(self):
        # The files as the balancer image holds them: nginx.conf and
        # nginx-replicas.conf as /etc/heatgeo/replicas.conf beside it.
        with tempfile.TemporaryDirectory() as prefix:
            p = pathlib.Path(prefix)
            (p / "temp").mkdir()
            (p / "nginx.conf").write_text(NGINX_CONF.read_text())
            (p / "replicas.conf").write_text(NGINX_REPLICAS_CONF.read_text())
            r = subprocess.run([NGINX_BIN, "-p", prefix + "/", "-c", str(p / "nginx.conf"), "-e", "stderr",
                                "-t"], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stderr)

    def test_rendering_replaces_only_addresses(self):
        original = NGINX_CONF.read_text()
        rendered, replicas = render_nginx_conf(9000, [9001, 9002, 9003], [9101, 9102, 9103])
        changed = [(a, b) for a, b in zip(original.splitlines(), rendered.splitlines()) if a != b]
        self.assertEqual(len(original.splitlines()), len(rendered.splitlines()))
        self.assertEqual([b.strip() for _, b in changed],
                         ["server 127.0.0.1:9101 max_fails=1 fail_timeout=5s;",
                          "server 127.0.0.1:9102 max_fails=1 fail_timeout=5s;",
                          "server 127.0.0.1:9103 max_fails=1 fail_timeout=5s;",
                          "listen 127.0.0.1:9101;",
                          "listen 127.0.0.1:9102;",
                          "listen 127.0.0.1:9103;",
                          "listen 127.0.0.1:9000;"])
        original = NGINX_REPLICAS_CONF.read_text()
        changed = [(a, b) for a, b in zip(original.splitlines(), replicas.splitlines()) if a != b]
        self.assertEqual([b.strip() for _, b in changed],
                         ["9101 127.0.0.1:9001;", "9102 127.0.0.1:9002;", "9103 127.0.0.1:9003;"])
        self.assertIn("hash $heatgeo_affinity consistent;", NGINX_CONF.read_text())
        self.assertIn("proxy_next_upstream error timeout non_idempotent;", NGINX_CONF.read_text())
        self.assertIn("include replicas.conf;", NGINX_CONF.read_text())

    def test_a_dead_replica_is_skipped_fast(self):
        text = NGINX_CONF.read_text()
        relay = text[text.index("listen 127.0.0.1:8081;"):]
        relay = relay[:relay.index("\n  }\n")]
        timeout = re.search(r"proxy_connect_timeout (\d+)ms;", relay)
        self.assertTrue(timeout and int(timeout.group(1)) <= 500, "the relay's connect timeout")
        self.assertIn("proxy_pass http://$heatgeo_replica;", relay)  # resolved per request
        self.assertIn("return 444;", relay)  # unreachable: an error the ring fails over on
        self.assertRegex(NGINX_REPLICAS_CONF.read_text(), r"(?m)^resolver 127\.0\.0\.11 valid=1s")


class Compose(unittest.TestCase):
    def setUp(self):
        self.doc = yaml.safe_load((DOCKER / "compose.yaml").read_text())
        self.services = self.doc["services"]

    def test_three_replicas_one_balancer_one_shared_volume(self):
        replicas = sorted(n for n in self.services if n.startswith("heatgeo-"))
        self.assertEqual(replicas, ["heatgeo-1", "heatgeo-2", "heatgeo-3"])
        # The balancer relays to exactly these services, on their port.
        self.assertEqual(re.findall(r"(heatgeo-\d+):8080;", NGINX_REPLICAS_CONF.read_text()), replicas)
        data_dir = next(l for l in dockerfile_stages()["runtime"]["lines"] if "HEATGEO_DATA_DIR=" in l)
        data_dir = re.search(r"HEATGEO_DATA_DIR=(\S+)", data_dir).group(1)
        self.assertIn("meshes", self.doc["volumes"])
        for name in replicas:
            s = self.services[name]
            self.assertEqual(s["build"]["target"], "runtime")
            self.assertEqual(s["volumes"], [f"meshes:{data_dir}"], name)
            self.assertEqual(s["environment"]["HEATGEO_REPLICA_NAME"], name)
            self.assertEqual(s["environment"]["HEATGEO_BALANCER_URL"], "http://balancer:8080")
        lb = self.services["balancer"]
        self.assertEqual(lb["build"]["target"], "balancer")
        self.assertIn("listen 8080;", NGINX_CONF.read_text())
        self.assertEqual(lb["ports"], ["8080:8080"])
        self.assertEqual(set(lb["depends_on"]), set(replicas))
        for stage in {s["build"]["target"] for s in self.services.values()}:
            self.assertIn(stage, dockerfile_stages())

    def test_every_variable_is_a_server_flag(self):
        known = server_env_vars()
        for name, s in self.services.items():
            for var in s.get("environment", {}):
                self.assertIn(var, known, name)


class Dockerfile(unittest.TestCase):
    def test_stages(self):
        stages = dockerfile_stages()
        self.assertEqual(list(stages), ["build", "balancer", "runtime"])  # runtime: the default target
        self.assertEqual(stages["build"]["from"], "debian:12")
        for name in ("balancer", "runtime"):
            lines = stages[name]["lines"]
            self.assertEqual(stages[name]["from"], "debian:12-slim")
            user = [l for l in lines if l.startswith("USER ")]
            self.assertEqual(len(user), 1)
            self.assertNotIn(user[0].split()[1], ("root", "0"))
        runtime = stages["runtime"]["lines"]
        (health,) = [l for l in runtime if l.startswith("HEALTHCHECK")]
        self.assertIn("/healthz", health)
        self.assertIn("COPY --from=build /src/build/server/heatgeo-server /usr/local/bin/heatgeo-server",
                      runtime)

    def test_build_steps_are_the_readmes_commands(self):
        runs = [l[len("RUN "):] for l in dockerfile_stages()["build"]["lines"] if l.startswith("RUN ")]
        self.assertEqual(len(runs), 3)
        for command in runs:
            self.assertTrue("\n" + command + "\n" in README, f"not a line of README.md: {command}")

    def test_runtime_installs_every_library_the_binary_links(self):
        (install,) = [l for l in dockerfile_stages()["runtime"]["lines"] if "apt-get install" in l]
        listed = set(re.search(r"--no-install-recommends (.*?) &&", install).group(1).split())
        # The packages whose files the binary loads (ldd, then dpkg -S).
        ldd = subprocess.run(["ldd", SERVER_BIN], capture_output=True, text=True, check=True).stdout
        libs = [subprocess.run(["readlink", "-f", p], capture_output=True, text=True).stdout.strip()
                for p in re.findall(r"=> (/\S+)", ldd)]
        needed = set()
        for lib in libs:
            owner = subprocess.run(["dpkg", "-S", lib], capture_output=True, text=True)
            if owner.returncode != 0:  # usrmerge: dpkg knows /lib, the loader reports /usr/lib
                owner = subprocess.run(["dpkg", "-S", lib.replace("/usr/lib/", "/lib/", 1)],
                                       capture_output=True, text=True)
            self.assertEqual(owner.returncode, 0, lib)
            needed.add(owner.stdout.split(":")[0])
        # What the listed packages bring along (installed dependencies, recursively),
        # from one dpkg-query over every installed package.
        table = subprocess.run(["dpkg-query", "-W", "-f=${Package}\t${Depends},${Pre-Depends}\n"],
                               capture_output=True, text=True, check=True).stdout
        depends = dict(line.split("\t", 1) for line in table.splitlines() if "\t" in line)
        closure, todo = set(), list(listed)
        while todo:
            pkg = todo.pop()
            if pkg in closure:
                continue
            self.assertIn(pkg, depends, f"{pkg} is not installed here")
            closure.add(pkg)
            for alternative in filter(None, (d.strip() for d in depends[pkg].split(","))):
                for choice in alternative.split("|"):
                    name = choice.split()[0].split(":")[0]
                    if name in depends:
                        todo.append(name)
                        break
        # libc6, libgcc-s1 and libstdc++6 are in debian:12-slim itself.
        missing = needed - closure - {"libc6", "libgcc-s1", "libstdc++6"}
        self.assertEqual(missing, set())


if __name__ == "__main__":
    unittest.main(verbosity=2)
