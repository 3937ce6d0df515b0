"""Three heatgeo-server replicas sharing one data directory behind nginx with
docker/nginx.conf (hash on the mesh ID, consistent), on loopback ports.
Checks against a single server run in the same test, which is the truth:
same IDs, same distances. Run under CTest (label `cluster`), or:
  HEATGEO_SERVER_BIN=build/server/heatgeo-server /usr/bin/python3 tests/cluster/test_cluster.py"""

import hashlib
import json
import secrets
import tempfile
import threading
import unittest

import pathlib

from cluster import Cluster
from harness import Server, concatenate, grid, icosphere, to_obj, to_off, validate, wait_until

MESHES = [
    icosphere(3),
    icosphere(2, radius=2.0),
    grid(24, 14),
    concatenate(grid(8, 8), icosphere(1, radius=0.5)),
    icosphere(3, radius=0.7),
    grid(30, 9, width=3.0),
    icosphere(2, radius=5.0),
    grid(12, 40),
]
QUERIES = [{"sources": [0]}, {"sources": [7, 33]}, {"source_sets": [[1], [20]]}]


def prepares(replica):
    """Preparations by reason, from the replica's own /metrics."""
    return {reason: replica.metric("heatgeo_prepare_duration_seconds_count", reason=reason)
            for reason in ("upload", "reload", "prepare", "fallback")}


def fields_of(body):
    return [f["distances"] for f in body["fields"]] if "fields" in body else [body["distances"]]


class ClusterTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        # The truth: one ordinary server, no balancer.
        cls.reference = {}
        with Server() as single:
            for mesh in MESHES:
                r = single.upload(to_off(mesh))
                assert r.status == 201, r
                mid = r.json()["id"]
                cls.reference[mid] = [fields_of(single.distance(mid, q).json()) for q in QUERIES]
        cls.ids = list(cls.reference)
        assert len(set(cls.ids)) == len(MESHES)

    def setUp(self):
        self.cluster = Cluster().start()
        self.nginx = self.cluster.nginx

    def tearDown(self):
        # HEATGEO_KEEP_LOGS=1 keeps nginx's and the replicas' logs (path in the output).
        self.cluster.cleanup()

    def query_all(self, expect_owner):
        """Every query of every mesh through nginx: the reference distances,
        answered by expect_owner(mid)."""
        for mid in self.ids:
            for q, want in zip(QUERIES, self.reference[mid]):
                r = self.nginx.distance(mid, q)
                self.assertEqual(r.status, 200, (mid, r))
                validate(r.json(), "distance_response.json")
                self.assertEqual(fields_of(r.json()), want, mid)
                self.assertEqual(r.headers["x-heatgeo-replica"], expect_owner(mid), mid)

    def upload_all(self):
        owner = {}
        for i, mesh in enumerate(MESHES):
            body = to_obj(mesh) if i % 2 else to_off(mesh)  # same IDs in either format
            r = self.nginx.upload(body)
            self.assertEqual(r.status, 201, r)
            doc = r.json()
            validate(doc, "upload_response.json")
            self.assertEqual(doc["id"], self.ids[i])
            self.assertEqual(doc["placement"], "owner")
            self.assertIn(doc["prepared_by"], [x.name for x in self.cluster.replicas])
            owner[doc["id"]] = doc["prepared_by"]
        return owner

    def test_affinity_failover_and_return(self):
        owner = self.upload_all()
        # Steady state: each mesh is answered by the replica that prepared it
        # at upload, and its first query already finds the solver in memory.
        for mid in self.ids:
            r = self.nginx.distance(mid, QUERIES[0])
            self.assertEqual(r.json()["cache"], "hit", mid)
        self.query_all(lambda mid: owner[mid])
        # Prepared once each, on its owner only; nothing prepared elsewhere.
        for rep in self.cluster.replicas:
            owned = sum(1 for m in self.ids if owner[m] == rep.name)
            self.assertEqual(prepares(rep), {"upload": 0, "reload": 0, "prepare": owned, "fallback": 0},
                             rep.name)
        self.assertEqual(sum(r.metric("heatgeo_upload_placements_total", via="owner")
                             for r in self.cluster.replicas), len(MESHES))
        # Every replica can serve every mesh (the shared directory), and lists them all.
        for rep in self.cluster.replicas:
            listed = {m["id"] for m in rep.request("GET", "/v1/meshes").json()["meshes"]}
            self.assertEqual(listed, set(self.ids), rep.name)

        # SIGKILL the owner of the first mesh.
        victim = self.cluster.replica(owner[self.ids[0]])
        lost = [m for m in self.ids if owner[m] == victim.name]
        victim.kill9()
        takeover = {}
        for mid in self.ids:
            r = self.nginx.distance(mid, QUERIES[0])
            self.assertEqual(r.status, 200, (mid, r))
            takeover[mid] = r.headers["x-heatgeo-replica"]
            self.assertNotEqual(takeover[mid], victim.name)
            if owner[mid] != victim.name:  # consistent hashing: the others stay put
                self.assertEqual(takeover[mid], owner[mid], mid)
        self.query_all(lambda mid: takeover[mid])
        # The survivors prepared each of the victim's meshes once, from the store.
        survivors = [r for r in self.cluster.replicas if r is not victim]
        self.assertEqual(sum(prepares(r)["reload"] for r in survivors), len(lost))
        # No acknowledged mesh was lost.
        listed = {m["id"] for m in self.nginx.request("GET", "/v1/meshes").json()["meshes"]}
        self.assertEqual(listed, set(self.ids))

        # Restart it on the same port: once nginx's fail_timeout (5 s) has
        # passed, it tries the replica again and the hash sends its meshes back.
        victim.start()

        def back_on_victim():
            r = self.nginx.distance(self.ids[0], QUERIES[0])
            self.assertEqual(r.status, 200, r)
            return r.headers["x-heatgeo-replica"] == victim.name
        wait_until(back_on_victim, "nginx to send the restarted replica its meshes again",
                   timeout=30, interval=0.5)
        self.query_all(lambda mid: owner[mid])
        self.assertEqual(prepares(victim)["reload"], len(lost))  # a fresh process: one each

    def test_concurrent_uploads_through_two_replicas_store_one_copy(self):
        mesh = to_off(grid(40, 40))
        a, b = self.cluster.replicas[0], self.cluster.replicas[1]
        results = [None, None]
        barrier = threading.Barrier(2)

        def send(i, rep):
            barrier.wait()
            results[i] = rep.upload(mesh)

        threads = [threading.Thread(target=send, args=(i, rep)) for i, rep in enumerate((a, b))]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        self.assertEqual(sorted(r.status for r in results), [200, 201], results)
        docs = [r.json() for r in results]
        for d in docs:
            validate(d, "upload_response.json")
        mid = docs[0]["id"]
        self.assertEqual(docs[1]["id"], mid)
        self.assertEqual([d["created"] for d in docs].count(True), 1)
        # One copy on disk, nothing left in tmp/.
        stored = sorted(p.name for p in (self.cluster.data_dir / "meshes").iterdir())
        self.assertEqual(stored, [mid + ".json", mid + ".mesh"])
        self.assertEqual(list((self.cluster.data_dir / "tmp").iterdir()), [])
        # Prepared once, on the owner, which serves it through nginx.
        total = sum(sum(prepares(r).values()) for r in self.cluster.replicas)
        self.assertEqual(total, 1)
        r = self.nginx.distance(mid, {"sources": [0]})
        self.assertEqual(r.status, 200)
        self.assertEqual(r.json()["cache"], "hit")
        self.assertEqual({d["prepared_by"] for d in docs}, {r.headers["x-heatgeo-replica"]})

    def test_delete_through_any_replica_is_seen_by_the_owner(self):
        r = self.nginx.upload(to_off(MESHES[0]))
        self.assertEqual(r.status, 201)
        mid, owner_name = r.json()["id"], r.json()["prepared_by"]
        owner = self.cluster.replica(owner_name)
        self.assertEqual(self.nginx.distance(mid, {"sources": [0]}).status, 200)
        self.assertEqual(owner.metric("heatgeo_cache_entries"), 1)
        other = next(x for x in self.cluster.replicas if x is not owner)
        self.assertEqual(other.request("DELETE", "/v1/meshes/" + mid).status, 204)
        # The owner still holds the solver in memory, and must not serve it.
        r = self.nginx.distance(mid, {"sources": [0]})
        self.assertEqual(r.status, 404, r)
        validate(r.json(), "error.json")
        self.assertEqual(r.headers["x-heatgeo-replica"], owner_name)
        self.assertEqual(owner.metric("heatgeo_cache_entries"), 0)
        for rep in self.cluster.replicas:
            self.assertEqual(rep.request("GET", "/v1/meshes/" + mid).status, 404, rep.name)
            self.assertEqual(rep.request("POST", f"/v1/meshes/{mid}/prepare").status, 404, rep.name)
        # Uploaded again, it is stored and prepared again.
        r = self.nginx.upload(to_off(MESHES[0]))
        self.assertEqual((r.status, r.json()["id"], r.json()["prepared_by"]), (201, mid, owner_name))


class ClusterWithKeys(unittest.TestCase):
    """--api-keys: the prepare call through nginx carries the uploading
    client's key, so the owner resolves the ID in that client's namespace."""

    def test_owner_prepares_in_the_clients_namespace(self):
        keys = {n: "hg_" + secrets.token_urlsafe(32) for n in ("alice", "bob")}
        clients = [{"name": n, "key_sha256": hashlib.sha256(k.encode()).hexdigest(), "role": "write"}
                   for n, k in keys.items()]
        mesh = icosphere(3)
        with Server() as single:  # auth off: the ID is the content ID
            content_id = single.upload(to_off(mesh)).json()["id"]
            want = single.distance(content_id, {"sources": [5]}).json()["distances"]
        with tempfile.TemporaryDirectory(prefix="heatgeo-keys-") as d:
            keyfile = pathlib.Path(d) / "keys.json"
            keyfile.write_text(json.dumps({"clients": clients, "defaults": {"requests_per_second": 0}}))
            with Cluster(3, ("--api-keys", str(keyfile))) as cluster:
                self.check_namespaces(cluster, keys, mesh, content_id, want)

    def check_namespaces(self, cluster, keys, mesh, content_id, want):
        nginx = cluster.nginx
        self.assertEqual(nginx.upload(to_off(mesh)).status, 401)
        for name, key in keys.items():
            auth = {"Authorization": f"Bearer {key}"}
            r = nginx.upload(to_off(mesh), headers=auth)
            self.assertEqual(r.status, 201, r)
            doc = r.json()
            validate(doc, "upload_response.json")
            # docs/security.md: SHA-256 of the owner and the content ID.
            self.assertEqual(doc["id"], hashlib.sha256(
                f"heatgeo-owner\n{name}\n{content_id}".encode()).hexdigest())
            self.assertEqual(doc["placement"], "owner")
            q = nginx.distance(doc["id"], {"sources": [5]}, headers=auth)
            self.assertEqual(q.status, 200, q)
            self.assertEqual((q.json()["cache"], q.headers["x-heatgeo-replica"]),
                             ("hit", doc["prepared_by"]))
            self.assertEqual(q.json()["distances"], want)
            self.assertEqual(nginx.request("POST", f"/v1/meshes/{doc['id']}/prepare").status, 401)
            other = {"Authorization": f"Bearer {keys['bob' if name == 'alice' else 'alice']}"}
            self.assertEqual(nginx.request("POST", f"/v1/meshes/{doc['id']}/prepare",
                                           headers=other).status, 404)
        fallbacks = sum(r.metric("heatgeo_upload_placements_total", via="fallback")
                        for r in cluster.replicas)
        self.assertEqual(fallbacks, 0)

if __name__ == "__main__":
    unittest.main(verbosity=2)
