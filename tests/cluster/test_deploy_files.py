"""What can be checked of docker/ without a Docker engine or a Kubernetes
cluster (README, "Replicas: nginx, Docker and Kubernetes"): nginx -t on docker/nginx.conf,
compose.yaml and the manifests parse as YAML and agree with each other, with
nginx.conf and with the server's real flags, the Dockerfile's build steps are
the README's commands, and its slim runtime installs every package that the
built binary's shared libraries come from.
  HEATGEO_SERVER_BIN=build/server/heatgeo-server /usr/bin/python3 tests/cluster/test_deploy_files.py"""

import re
import subprocess
import unittest

import yaml

from cluster import NGINX_CONF, Nginx, render_nginx_conf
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


def nginx_maps(text):
    """The maps that define the hash key, whitespace-normalized."""
    maps = re.findall(r"map \$\S+ \$heatgeo_(?:mesh_id|affinity) \{[^}]*\}", text)
    return [re.sub(r"\s+", " ", m) for m in maps]


class NginxConfig(unittest.TestCase):
    def test_nginx_accepts_the_configuration(self):
        nginx = Nginx(18080, [18081, 18082, 18083])
        try:
            rc, output = nginx.check()
            self.assertEqual(rc, 0, output)
            self.assertIn("test is successful", output)
        finally:
            nginx.cleanup()

    def test_rendering_replaces_only_addresses(self):
        original = NGINX_CONF.read_text()
        rendered = render_nginx_conf(9000, [9001, 9002, 9003])
        changed = [(a, b) for a, b in zip(original.splitlines(), rendered.splitlines()) if a != b]
        self.assertEqual(len(original.splitlines()), len(rendered.splitlines()))
        self.assertEqual([b.strip() for _, b in changed],
                         ["server 127.0.0.1:9001 max_fails=1 fail_timeout=5s;",
                          "server 127.0.0.1:9002 max_fails=1 fail_timeout=5s;",
                          "server 127.0.0.1:9003 max_fails=1 fail_timeout=5s;",
                          "listen 127.0.0.1:9000;"])
        self.assertIn("hash $heatgeo_affinity consistent;", original)
        self.assertIn("proxy_next_upstream error timeout non_idempotent;", original)


class Compose(unittest.TestCase):
    def setUp(self):
        self.doc = yaml.safe_load((DOCKER / "compose.yaml").read_text())
        self.services = self.doc["services"]

    def test_three_replicas_one_balancer_one_shared_volume(self):
        replicas = sorted(n for n in self.services if n.startswith("heatgeo-"))
        self.assertEqual(replicas, ["heatgeo-1", "heatgeo-2", "heatgeo-3"])
        # nginx.conf's upstream names exactly these services, on their port.
        self.assertEqual(re.findall(r"server (heatgeo-\d+):8080", NGINX_CONF.read_text()), replicas)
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


class Kubernetes(unittest.TestCase):
    def setUp(self):
        self.docs = {}
        for path in sorted((DOCKER / "k8s").glob("*.yaml")):
            for d in yaml.safe_load_all(path.read_text()):
                self.docs[d["kind"]] = d

    def test_manifests(self):
        self.assertEqual(set(self.docs), {"PersistentVolumeClaim", "Deployment", "Service", "Ingress",
                                          "ConfigMap"})
        pvc, dep, svc, ing = (self.docs[k] for k in ("PersistentVolumeClaim", "Deployment", "Service",
                                                     "Ingress"))
        self.assertEqual(pvc["spec"]["accessModes"], ["ReadWriteMany"])
        spec = dep["spec"]
        self.assertEqual(spec["replicas"], 3)
        pod = spec["template"]["spec"]
        (container,) = pod["containers"]
        self.assertEqual(container["readinessProbe"]["httpGet"]["path"], "/readyz")
        self.assertEqual(container["livenessProbe"]["httpGet"]["path"], "/healthz")
        port = container["ports"][0]
        self.assertEqual(port["containerPort"], 8080)  # the image's HEATGEO_PORT
        self.assertEqual(container["readinessProbe"]["httpGet"]["port"], port["name"])
        (volume,) = pod["volumes"]
        self.assertEqual(volume["persistentVolumeClaim"]["claimName"], pvc["metadata"]["name"])
        self.assertEqual(container["volumeMounts"][0]["mountPath"], "/var/lib/heatgeo/data")
        self.assertTrue(pod["securityContext"]["runAsNonRoot"])
        known = server_env_vars()
        for env in container["env"]:
            self.assertIn(env["name"], known)
        labels = spec["template"]["metadata"]["labels"]
        self.assertEqual(spec["selector"]["matchLabels"], labels)
        self.assertEqual(svc["spec"]["selector"], labels)
        backend = ing["spec"]["rules"][0]["http"]["paths"][0]["backend"]["service"]
        self.assertEqual(backend["name"], svc["metadata"]["name"])
        annotations = ing["metadata"]["annotations"]
        self.assertEqual(annotations["nginx.ingress.kubernetes.io/upstream-hash-by"], "$heatgeo_affinity")
        self.assertEqual(annotations["nginx.ingress.kubernetes.io/proxy-next-upstream"],
                         "error timeout non_idempotent")
        # The controller's maps are docker/nginx.conf's, character for character.
        snippet = self.docs["ConfigMap"]["data"]["http-snippet"]
        self.assertEqual(nginx_maps(snippet), nginx_maps(NGINX_CONF.read_text()))
        self.assertEqual(len(nginx_maps(snippet)), 2)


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
