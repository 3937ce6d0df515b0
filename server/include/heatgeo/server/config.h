// The server's configuration: every knob has a command-line flag and a
// HEATGEO_* environment variable (the flag wins), with defaults that need
// nothing else running (a local data folder, loopback only).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace heatgeo::server {

struct Limits {
  std::uint64_t max_upload_bytes = std::uint64_t{256} << 20;  // mesh bodies, after decoding
  std::uint64_t max_query_bytes = std::uint64_t{16} << 20;    // JSON query bodies
  std::uint64_t max_vertices = 5'000'000;
  std::size_t max_sources = 10'000;  // per source set, and for targets
  std::size_t max_batch = 64;        // source sets per query
  // Targets per path query: each costs a trace, about 80 ms on one thread on
  // a 400k-vertex mesh (bench/paths.sh), so 100 stay well inside the
  // request timeout there.
  std::size_t max_path_targets = 100;
  double request_timeout_s = 30.0;   // waiting for query threads or a preparation
  // Exact queries ("method": "exact") cost O(n^1.5) or more: their own
  // bounds. A larger mesh is refused (413); a run past the time is stopped
  // (504 exact_timeout). Defaults: about 10 s of work on one core.
  std::uint64_t exact_max_vertices = 200'000;
  double exact_timeout_ms = 10'000;
  // /nearest and /table (docs/nearest.md): points per nearest request, and a
  // table's rows (sources), columns (targets) and cells (rows × columns).
  std::size_t max_nearest_points = 100'000;
  std::size_t max_table_rows = 10'000;
  std::size_t max_table_cols = 100'000;
  std::size_t max_table_cells = 50'000'000;
  // Table rows solved per chunk (one distanceTable, streamed before the
  // next): 32 to 64 were fastest per row in bench_table (docs/nearest.md).
  std::size_t table_chunk = 64;
};

struct Config {
  std::string host = "127.0.0.1";
  int port = 8080;
  std::string data_dir = "./heatgeo-data";
  std::size_t cache_mb = 1024;
  // HTTP worker threads: each open connection holds one while it is served
  // or kept alive, so this bounds concurrent connections, not CPU use.
  std::size_t threads = 64;
  // Thread units of the queries running at once (CPU work); 0 = hardware threads.
  std::size_t solve_threads = 0;
  // Most units (threads) one query takes: it takes as many as are free when
  // it starts, at least one, at most this. 0 = solve_threads, so that a
  // query alone on the server runs with every thread the core can use, and
  // concurrent queries share the units instead of oversubscribing the cores.
  std::size_t query_threads = 0;
  // Requests allowed to wait for thread units before 503 Overloaded.
  std::size_t max_queue = 256;
  Limits limits;
  // Socket-level protections (see docs/security.md).
  double read_timeout_s = 5.0;
  double write_timeout_s = 5.0;
  double keep_alive_timeout_s = 2.0;
  std::size_t keep_alive_max = 100;
  // Shutdown on SIGTERM or SIGINT: for drain_seconds /readyz answers 503
  // while every request is still served (balancers and endpoints stop
  // sending), then the listener closes and requests in flight get up to
  // stop_timeout_s to finish.
  double drain_seconds = 5.0;
  double stop_timeout_s = 60.0;
  // Origins allowed by CORS; "*" allows any. Empty: no CORS headers.
  std::vector<std::string> cors_origins;
  // The web viewer's files, served at /. Empty: defaultWebRoot() (installed
  // next to the executable, else the build tree's).
  std::string web_root;
  std::string log_level = "info";
  // Clients, keys and fairness (docs/security.md).
  std::string api_keys_file;  // empty: authentication off (one local user)
  std::string tls_cert;       // PEM; with tls_key: serve HTTPS
  std::string tls_key;
  // Preparations run on their own threads, at a lower CPU priority, so that
  // queries never wait behind them; 0 = max(1, solve_threads / 2).
  std::size_t prepare_threads = 0;
  std::size_t max_prepare_queue = 64;
  int prepare_nice = 10;
  // Several replicas behind a balancer (docs/deployment.md). replica_name is
  // sent as X-Heatgeo-Replica on every response (empty: no header).
  // balancer_url ("http://host:port", empty: none) is where an upload asks
  // for POST /v1/meshes/{id}/prepare, so that the balancer's hash sends it to
  // the mesh's owner; balancer_timeout_s bounds that call.
  std::string replica_name;
  std::string balancer_url;
  double balancer_timeout_s = 300.0;
  // Batched queries (more than one source set) run on solve_threads worker
  // threads of their own at this nice; the threads they solve with count in
  // the same budget (solve_threads units) as single queries'.
  int batch_nice = 5;

  std::uint64_t cacheBytes() const { return std::uint64_t{cache_mb} << 20; }
};

// `c` with its 0 ("automatic") counts resolved: solve_threads to the
// hardware's, prepare_threads to half of it, query_threads to solve_threads
// (and never more than solve_threads).
Config normalized(Config c);

// Parses flags and HEATGEO_* variables (normalized). Returns nullopt after printing help
// or an error (the exit code is then in `exit_code`).
std::optional<Config> parseConfig(int argc, char** argv, int& exit_code);

struct HttpEndpoint {
  std::string host;
  int port = 80;
};
// "http://host[:port][/]" → host and port; nullopt for anything else (https,
// a path, a bad port).
std::optional<HttpEndpoint> parseHttpUrl(const std::string& url);

// Splits "a, b,c" into {"a", "b", "c"}.
std::vector<std::string> splitList(const std::string& text);

}  // namespace heatgeo::server
