"""docker/k8s rendered with `kubectl kustomize` (base and the example
overlay), validated offline against the Kubernetes API schemas
(tests/cluster/schema), and held to what a production deployment needs: the
images the README's build commands produce, the images' users, the
restricted Pod Security profile, probes with timeouts, a drain that the
grace period covers, disruption budgets and spreading, threads and cache
sized from the container's limits, and a balancer that routes to exactly
the StatefulSet's pods (docs/deployment.md, "Kubernetes").
  HEATGEO_SERVER_BIN=build/server/heatgeo-server HEATGEO_KUBECTL=kubectl HEATGEO_NODE=node \\
  HEATGEO_K8S_SCHEMA_MODULES=build/tests/cluster/schema/node_modules \\
  /usr/bin/python3 tests/cluster/test_k8s_manifests.py"""

import json
import os
import re
import subprocess
import tempfile
import unittest
import pathlib

import yaml

from cluster import NGINX_BIN, NGINX_CONF
from harness import SERVER_BIN, SOURCE_DIR

K8S = SOURCE_DIR / "docker" / "k8s"
DOCKERFILE = (SOURCE_DIR / "docker" / "Dockerfile").read_text()
README = (SOURCE_DIR / "README.md").read_text()
KUBECTL = os.environ.get("HEATGEO_KUBECTL", "kubectl")
NODE = os.environ.get("HEATGEO_NODE", "node")
SCHEMA_MODULES = os.environ["HEATGEO_K8S_SCHEMA_MODULES"]
# Variables the server's container may set that are not server flags.
RUNTIME_VARS = {"OPENBLAS_NUM_THREADS"}


def render(directory):
    r = subprocess.run([KUBECTL, "kustomize", str(directory)], capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"kubectl kustomize {directory}: {r.stderr}")
    return [d for d in yaml.safe_load_all(r.stdout) if d]


def server_env_vars():
    out = subprocess.run([SERVER_BIN, "--help"], capture_output=True, text=True, check=True).stdout
    return set(re.findall(r"HEATGEO_[A-Z_]+", out))


def quantity(text):
    """A Kubernetes quantity ("2", "500m", "4Gi", "2Mi") as a number."""
    units = {"m": 1e-3, "": 1, "Ki": 2**10, "Mi": 2**20, "Gi": 2**30, "Ti": 2**40, "k": 1e3, "M": 1e6,
             "G": 1e9}
    m = re.fullmatch(r"([0-9.]+)([A-Za-z]*)", str(text))
    return float(m.group(1)) * units[m.group(2)]


def image_user(stage):
    """(uid, gid) that a Dockerfile stage creates and runs as."""
    body = DOCKERFILE.split(f" AS {stage}\n")[1].split("\nFROM ")[0]
    gid = int(re.search(r"groupadd --gid (\d+)", body).group(1))
    uid = int(re.search(r"useradd --uid (\d+) --gid (\d+)", body).group(1))
    user = re.search(r"^USER (\d+):(\d+)$", body, re.M)
    assert user and (int(user.group(1)), int(user.group(2))) == (uid, gid), stage
    return uid, gid


class Rendered(unittest.TestCase):
    """Checks that hold for the base and for every overlay."""

    directories = [K8S / "base", K8S / "overlays" / "example"]

    @classmethod
    def setUpClass(cls):
        cls.rendered = {d.name: render(d) for d in cls.directories}

    def objects(self, name):
        return {(o["kind"], o["metadata"]["name"]): o for o in self.rendered[name]}

    def test_valid_against_the_api_schemas(self):
        for name, objects in self.rendered.items():
            r = subprocess.run([NODE, str(pathlib.Path(__file__).parent / "schema" / "validate.mjs"),
                                "--modules", SCHEMA_MODULES],
                               input=json.dumps(objects), capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, f"{name}:\n{r.stdout}{r.stderr}")
            self.assertIn(f"{len(objects)} objects, 0 problems", r.stdout)

    def test_the_validator_rejects_what_the_api_would(self):
        # Independent of the manifests: a misspelt field, a wrong type and a
        # missing required field are each reported.
        bad = [{"apiVersion": "v1", "kind": "Pod", "metadata": {"name": "p"},
                "spec": {"containers": [{"name": "c", "image": "i",
                                         "securityContext": {"runAsNonRot": True}}]}},
               {"apiVersion": "policy/v1", "kind": "PodDisruptionBudget", "metadata": {"name": "b"},
                "spec": {"minAvailable": 1, "selector": {"matchLabels": {"a": 1.5}}}},
               {"apiVersion": "apps/v1", "kind": "Deployment", "metadata": {"name": "d"},
                "spec": {"template": {}}}]
        r = subprocess.run([NODE, str(pathlib.Path(__file__).parent / "schema" / "validate.mjs"),
                            "--modules", SCHEMA_MODULES],
                           input=json.dumps(bad), capture_output=True, text=True)
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertIn("runAsNonRot: unknown field", r.stdout)
        self.assertIn("PodDisruptionBudget/b", r.stdout)
        self.assertIn("Deployment/d", r.stdout)

    def test_kinds(self):
        for name in self.rendered:
            kinds = sorted(k for k, _ in self.objects(name))
            self.assertEqual(kinds, ["ConfigMap", "Deployment", "Namespace", "PersistentVolumeClaim",
                                     "PodDisruptionBudget", "PodDisruptionBudget", "Service", "Service",
                                     "StatefulSet"], name)
            namespaces = {o["metadata"].get("namespace") for o in self.rendered[name]
                          if o["kind"] != "Namespace"}
            self.assertEqual(namespaces, {"heatgeo"})

    def test_pods_meet_the_restricted_profile(self):
        for name in self.rendered:
            for (kind, wname), o in self.objects(name).items():
                if kind not in ("StatefulSet", "Deployment"):
                    continue
                pod = o["spec"]["template"]["spec"]
                where = f"{name} {wname}"
                self.assertIs(pod["automountServiceAccountToken"], False, where)
                psc = pod["securityContext"]
                self.assertIs(psc["runAsNonRoot"], True, where)
                self.assertEqual(psc["seccompProfile"], {"type": "RuntimeDefault"}, where)
                stage = "runtime" if kind == "StatefulSet" else "balancer"
                self.assertEqual((psc["runAsUser"], psc["runAsGroup"]), image_user(stage), where)
                for v in pod["volumes"]:
                    self.assertTrue({"configMap", "emptyDir", "persistentVolumeClaim"} & set(v), where)
                for c in pod["containers"]:
                    sc = c["securityContext"]
                    self.assertIs(sc["allowPrivilegeEscalation"], False, where)
                    self.assertIs(sc["readOnlyRootFilesystem"], True, where)
                    self.assertEqual(sc["capabilities"], {"drop": ["ALL"]}, where)
                    self.assertNotIn("privileged", sc)
                    for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
                        self.assertIn("timeoutSeconds", c[probe], f"{where} {probe}")
                        self.assertIn("periodSeconds", c[probe], f"{where} {probe}")
                    for kind_ in ("requests", "limits"):
                        self.assertEqual(set(c["resources"][kind_]), {"cpu", "memory"}, where)
                    self.assertLessEqual(quantity(c["resources"]["requests"]["cpu"]),
                                         quantity(c["resources"]["limits"]["cpu"]))
                # Spread over nodes, and one disruption budget for exactly these pods.
                labels = o["spec"]["template"]["metadata"]["labels"]
                self.assertEqual(o["spec"]["selector"]["matchLabels"], labels)
                spread = pod["topologySpreadConstraints"]
                self.assertIn("kubernetes.io/hostname", [s["topologyKey"] for s in spread], where)
                for s in spread:
                    self.assertEqual(s["labelSelector"]["matchLabels"], labels, where)
                budgets = [b for (k, _), b in self.objects(name).items()
                           if k == "PodDisruptionBudget" and b["spec"]["selector"]["matchLabels"] == labels]
                self.assertEqual(len(budgets), 1, where)
                budget = budgets[0]["spec"]
                replicas = o["spec"]["replicas"]
                allowed = budget.get("maxUnavailable", replicas - budget.get("minAvailable", 0))
                self.assertTrue(1 <= allowed < replicas, where)  # drains proceed, never all at once

    def replica_pod(self, name):
        (sts,) = [o for (k, _), o in self.objects(name).items() if k == "StatefulSet"]
        return sts, sts["spec"]["template"]["spec"]

    def test_replicas(self):
        known = server_env_vars() | RUNTIME_VARS
        for name in self.rendered:
            objects = self.objects(name)
            sts, pod = self.replica_pod(name)
            (c,) = pod["containers"]
            env = {e["name"]: e for e in c["env"]}
            self.assertLessEqual(set(env), known, name)
            self.assertEqual(c["readinessProbe"]["httpGet"]["path"], "/readyz")
            self.assertEqual(c["livenessProbe"]["httpGet"]["path"], "/healthz")
            self.assertEqual(c["ports"][0]["containerPort"], 8080)  # the image's HEATGEO_PORT
            self.assertEqual(c["ports"][0]["name"], c["readinessProbe"]["httpGet"]["port"])
            # Threads from the CPU limit, the cache from the memory limit.
            for var in ("HEATGEO_SOLVE_THREADS", "OPENBLAS_NUM_THREADS"):
                ref = env[var]["valueFrom"]["resourceFieldRef"]
                self.assertEqual((ref["resource"], quantity(ref["divisor"])), ("limits.cpu", 1), var)
            ref = env["HEATGEO_CACHE_MB"]["valueFrom"]["resourceFieldRef"]
            self.assertEqual(ref["resource"], "limits.memory")
            limit = quantity(c["resources"]["limits"]["memory"])
            cache_mib = limit / quantity(ref["divisor"])
            self.assertTrue(0.25 * limit <= cache_mib * 2**20 <= 0.75 * limit, cache_mib)
            # Guaranteed QoS: the CPU limit the threads come from is reserved.
            self.assertEqual(c["resources"]["requests"], c["resources"]["limits"])
            # The drain: longer than the balancer's DNS cache (valid=), and the
            # grace period covers it with room for requests in flight.
            drain = int(env["HEATGEO_DRAIN_SECONDS"]["value"])
            self.assertGreaterEqual(drain, 5)
            self.assertGreaterEqual(pod["terminationGracePeriodSeconds"], drain + 30)
            valid = re.search(r"valid=(\d+)s", (K8S / "base" / "balancer-replicas.conf").read_text())
            self.assertGreater(drain, 2 * int(valid.group(1)))
            # A rolling update waits until nginx retries the restarted pod.
            fail_timeout = int(re.search(r"fail_timeout=(\d+)s", NGINX_CONF.read_text()).group(1))
            self.assertGreater(sts["spec"]["minReadySeconds"], fail_timeout)
            # The shared store.
            (mount,) = [m for m in c["volumeMounts"] if m["mountPath"] == "/var/lib/heatgeo/data"]
            self.assertIn("HEATGEO_DATA_DIR=/var/lib/heatgeo/data", DOCKERFILE)
            (volume,) = [v for v in pod["volumes"] if v["name"] == mount["name"]]
            pvc = objects[("PersistentVolumeClaim", volume["persistentVolumeClaim"]["claimName"])]
            self.assertEqual(pvc["spec"]["accessModes"], ["ReadWriteMany"])
            self.assertEqual(pod["securityContext"]["fsGroup"], image_user("runtime")[1])
            # The headless Service that gives each pod its DNS name.
            svc = objects[("Service", sts["spec"]["serviceName"])]
            self.assertEqual(svc["spec"]["clusterIP"], "None")
            self.assertIs(svc["spec"]["publishNotReadyAddresses"], False)
            self.assertEqual(svc["spec"]["selector"], sts["spec"]["selector"]["matchLabels"])
            # The balancer the replicas send /prepare through is the balancer's Service.
            url = re.fullmatch(r"http://([a-z0-9-]+):(\d+)", env["HEATGEO_BALANCER_URL"]["value"])
            lb_svc = objects[("Service", url.group(1))]
            self.assertEqual(lb_svc["spec"]["ports"][0]["port"], int(url.group(2)))

    def test_balancer_routes_to_the_statefulset(self):
        for name in self.rendered:
            objects = self.objects(name)
            sts, pod = self.replica_pod(name)
            (lb,) = [o for (k, _), o in objects.items() if k == "Deployment"]
            lb_pod = lb["spec"]["template"]["spec"]
            (c,) = lb_pod["containers"]
            self.assertEqual(objects[("Service", "heatgeo")]["spec"]["selector"],
                             lb["spec"]["template"]["metadata"]["labels"])
            mounts = {m["mountPath"]: m for m in c["volumeMounts"]}
            # The image runs nginx -p /var/lib/heatgeo-nginx/ -c /etc/heatgeo/nginx.conf;
            # nginx.conf includes replicas.conf from its own directory and
            # writes only under temp/ of the prefix.
            self.assertIn('"-p", "/var/lib/heatgeo-nginx/", "-c", "/etc/heatgeo/nginx.conf"', DOCKERFILE)
            self.assertIn("include replicas.conf;", NGINX_CONF.read_text())
            self.assertIn("/var/lib/heatgeo-nginx/temp", mounts)
            conf_mount = mounts["/etc/heatgeo/replicas.conf"]
            (volume,) = [v for v in lb_pod["volumes"] if v["name"] == conf_mount["name"]]
            cm = objects[("ConfigMap", volume["configMap"]["name"])]
            replicas_conf = cm["data"][conf_mount["subPath"]]
            # One ring port per StatefulSet pod, each relaying to that pod's DNS name.
            ns = sts["metadata"]["namespace"]
            expected = [f"{sts['metadata']['name']}-{i}.{sts['spec']['serviceName']}.{ns}.svc.cluster.local:"
                        f"{pod['containers'][0]['ports'][0]['containerPort']}"
                        for i in range(sts["spec"]["replicas"])]
            mapping = re.findall(r"^\s*(\d+) (\S+);$", replicas_conf, re.M)
            self.assertEqual([target for _, target in mapping], expected, name)
            ring = re.findall(r"server 127\.0\.0\.1:(\d+) ", NGINX_CONF.read_text())
            self.assertEqual([port for port, _ in mapping], ring)
            self.assertRegex(replicas_conf, r"(?m)^resolver kube-dns\.kube-system\.svc\.cluster\.local ")
            # nginx accepts nginx.conf with this replicas.conf. Its resolver's
            # name exists only inside a cluster, so it is replaced by an address.
            with tempfile.TemporaryDirectory() as prefix:
                p = pathlib.Path(prefix)
                (p / "temp").mkdir()
                (p / "nginx.conf").write_text(NGINX_CONF.read_text())
                (p / "replicas.conf").write_text(re.sub(r"(?m)^resolver \S+", "resolver 127.0.0.1",
                                                         replicas_conf))
                r = subprocess.run([NGINX_BIN, "-p", prefix + "/", "-c", str(p / "nginx.conf"), "-e",
                                    "stderr", "-t"], capture_output=True, text=True)
                self.assertEqual(r.returncode, 0, r.stderr)


class Images(unittest.TestCase):
    def test_images_are_what_the_readme_builds(self):
        built = {m.group(2): m.group(1)
                 for m in re.finditer(r"docker build -f docker/Dockerfile (?:--target (\w+) )?-t (\S+) \.",
                                      README)}
        self.assertEqual(built, {"heatgeo-server": None, "heatgeo-balancer": "balancer"})
        base = {c["name"]: c["image"] for o in render(K8S / "base") if o["kind"] in ("StatefulSet", "Deployment")
                for c in o["spec"]["template"]["spec"]["containers"]}
        # No registry, no tag but the one `docker build -t NAME` gives.
        self.assertEqual(base, {"heatgeo": "heatgeo-server:latest", "nginx": "heatgeo-balancer:latest"})
        for o in render(K8S / "base"):
            if o["kind"] in ("StatefulSet", "Deployment"):
                for c in o["spec"]["template"]["spec"]["containers"]:
                    self.assertEqual(c["imagePullPolicy"], "IfNotPresent")  # a local image is not pulled
        compose = yaml.safe_load((SOURCE_DIR / "docker" / "compose.yaml").read_text())["services"]
        self.assertEqual({s["image"] for n, s in compose.items() if n.startswith("heatgeo-")},
                         {"heatgeo-server:latest"})
        self.assertEqual(compose["balancer"]["image"], "heatgeo-balancer:latest")


class Storage(unittest.TestCase):
    def test_the_claim_names_the_classes_that_work(self):
        (base,) = [o for o in render(K8S / "base") if o["kind"] == "PersistentVolumeClaim"]
        self.assertNotIn("storageClassName", base["spec"])  # a cluster's default is seldom RWX
        (example,) = [o for o in render(K8S / "overlays" / "example") if o["kind"] == "PersistentVolumeClaim"]
        self.assertTrue(example["spec"]["storageClassName"])
        text = (K8S / "base" / "storage.yaml").read_text()
        for fs in ("NFS", "CephFS", "EFS", "Filestore", "SMB", "hard links", "rename", "flock"):
            self.assertIn(fs, text)

    def test_no_ingress_nginx(self):
        for path in (SOURCE_DIR / "docker").rglob("*"):
            if path.is_file():
                self.assertNotIn("ingress-nginx", path.read_text(), path)
                self.assertNotIn("kind: Ingress", path.read_text(), path)


if __name__ == "__main__":
    unittest.main(verbosity=2)
