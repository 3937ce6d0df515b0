"""Durability and shutdown of heatgeo-server: restart, kill -9 at random
moments during uploads, SIGTERM with a request in flight.
Run: HEATGEO_SERVER_BIN=... /usr/bin/python3 test_durability.py"""

import json
import random
import signal
import socket
import tempfile
import threading
import time
import unittest

from harness import Server, accepted_by_server, grid, icosphere, to_off, wait_until


class Durability(unittest.TestCase):
    def test_restart_serves_the_same_meshes(self):
        with tempfile.TemporaryDirectory() as d:
            server = Server(data_dir=d).start()
            meshes = [to_off(icosphere(2)), to_off(grid(6, 5)), to_off(icosphere(1, radius=2.0))]
            ids, reports, fields = [], [], []
            for m in meshes:
                r = server.upload(m)
                self.assertEqual(r.status, 201, r)
                ids.append(r.json()["id"])
                reports.append(r.json()["report"])
                fields.append(server.distance(ids[-1], {"sources": [1]}).json()["distances"])
            self.assertEqual(server.stop(), 0)

            server = Server(data_dir=d).start()
            try:
                listed = {m["id"] for m in server.request("GET", "/v1/meshes").json()["meshes"]}
                self.assertEqual(listed, set(ids))
                for mid, report, field in zip(ids, reports, fields):
                    got = server.request("GET", "/v1/meshes/" + mid).json()
                    self.assertEqual(got["report"], report)
                    self.assertEqual(got["cache"]["state"], "on_disk")
                    q = server.distance(mid, {"sources": [1]}).json()
                    self.assertEqual(q["cache"], "miss")
                    self.assertEqual(q["distances"], field)
                # Uploading again after the restart finds the stored mesh.
                again = server.upload(meshes[0])
                self.assertEqual(again.status, 200)
                self.assertEqual(again.json()["id"], ids[0])
            finally:
                self.assertEqual(server.stop(), 0)

    def test_kill_9_never_loses_or_exposes_partial_meshes(self):
        rng = random.Random(11)
        with tempfile.TemporaryDirectory() as d:
            acked = {}
            counter = [0]
            for round_ in range(5):
                server = Server(data_dir=d).start()
                # Everything acknowledged before is still served, identically.
                for mid, field in acked.items():
                    r = server.distance(mid, {"sources": [0]})
                    self.assertEqual(r.status, 200, (round_, mid, r))
                    self.assertEqual(r.json()["distances"], field)
                listed = server.request("GET", "/v1/meshes").json()["meshes"]
                for m in listed:  # nothing half-written is visible
                    r = server.distance(m["id"], {"sources": [0]})
                    self.assertEqual(r.status, 200, (round_, m, r))
                stop = threading.Event()

                def uploader():
                    while not stop.is_set():
                        counter[0] += 1
                        mesh = to_off(grid(30, 30, offset=(0.0, 0.0, float(counter[0]))))
                        try:
                            r = server.upload(mesh)
                            if r.status == 201:
                                mid = r.json()["id"]
                                q = server.distance(mid, {"sources": [0]})
                                acked[mid] = None if q.status != 200 else q.json()["distances"]
                        except OSError:
                            return

                threads = [threading.Thread(target=uploader) for _ in range(2)]
                for t in threads:
                    t.start()
                # The kill point itself is what is tested: SIGKILL at a
                # random moment of the upload stream, not at a known state.
                time.sleep(rng.uniform(0.3, 1.2))
                server.kill9()
                stop.set()
                for t in threads:
                    t.join()
                # Acknowledged uploads whose follow-up query the kill cut off
                # are still checked for presence next round.
                for mid in [m for m, f in acked.items() if f is None]:
                    del acked[mid]
                    acked_missing_query.append(mid)
            server = Server(data_dir=d).start()
            try:
                for mid in acked_missing_query:
                    self.assertEqual(server.request("GET", "/v1/meshes/" + mid).status, 200, mid)
                for mid in acked:
                    self.assertEqual(server.request("GET", "/v1/meshes/" + mid).status, 200, mid)
                self.assertGreater(len(acked), 3)
            finally:
                self.assertEqual(server.stop(), 0)

    def test_sigterm_finishes_requests_in_flight(self):
        with tempfile.TemporaryDirectory() as d:
            server = Server(data_dir=d).start()
            body = to_off(icosphere(3))
            s = socket.create_connection(("127.0.0.1", server.port), timeout=20)
            s.sendall(b"POST /v1/meshes HTTP/1.1\r\nHost: test\r\nContent-Type: application/off\r\n"
                      + f"Content-Length: {len(body)}\r\n\r\n".encode() + body[:len(body) // 2])
            # In flight once the server holds the connection (not just the
            # kernel's accept queue, which closing the listener resets).
            wait_until(lambda: accepted_by_server(s), "the server to accept the upload")
            server.proc.send_signal(signal.SIGTERM)

            def refused():
                try:
                    socket.create_connection(("127.0.0.1", server.port), timeout=2).close()
                    return False
                except OSError:
                    return True
            wait_until(refused, "the server to stop accepting connections after SIGTERM")
            self.assertIsNone(server.proc.poll(), "exited with a request in flight")
            s.sendall(body[len(body) // 2:])
            reply = b""
            while b"\r\n\r\n" not in reply or not reply.rstrip().endswith(b"}"):
                chunk = s.recv(65536)
                if not chunk:
                    break
                reply += chunk
            s.close()
            self.assertTrue(reply.startswith(b"HTTP/1.1 201"), reply[:200])
            mid = json.loads(reply.split(b"\r\n\r\n", 1)[1])["id"]
            self.assertEqual(server.proc.wait(15), 0)
            server.proc = None
            server.log.close()
            with Server(data_dir=d) as again:
                self.assertEqual(again.request("GET", "/v1/meshes/" + mid).status, 200)


acked_missing_query = []

if __name__ == "__main__":
    unittest.main(verbosity=2)
