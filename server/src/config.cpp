#include "heatgeo/server/config.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <thread>

namespace heatgeo::server {

std::vector<std::string> splitList(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find(',', start);
    if (end == std::string::npos) end = text.size();
    std::string item = text.substr(start, end - start);
    const auto first = item.find_first_not_of(" \t");
    const auto last = item.find_last_not_of(" \t");
    if (first != std::string::npos) out.push_back(item.substr(first, last - first + 1));
    start = end + 1;
  }
  return out;
}

std::optional<HttpEndpoint> parseHttpUrl(const std::string& url) {
  constexpr std::string_view kScheme = "http://";
  if (url.rfind(kScheme, 0) != 0) return std::nullopt;
  std::string rest = url.substr(kScheme.size());
  if (!rest.empty() && rest.back() == '/') rest.pop_back();
  if (rest.empty() || rest.find_first_of("/?#@ ") != std::string::npos) return std::nullopt;
  HttpEndpoint out;
  const auto colon = rest.rfind(':');
  if (colon == std::string::npos) {
    out.host = rest;
    return out;
  }
  out.host = rest.substr(0, colon);
  const std::string port = rest.substr(colon + 1);
  if (out.host.empty() || port.empty() || port.size() > 5 ||
      port.find_first_not_of("0123456789") != std::string::npos) {
    return std::nullopt;
  }
  out.port = std::stoi(port);
  if (out.port < 1 || out.port > 65535) return std::nullopt;
  return out;
}

Config normalized(Config c) {
  if (c.solve_threads == 0) c.solve_threads = std::max(1u, std::thread::hardware_concurrency());
  if (c.prepare_threads == 0) c.prepare_threads = std::max<std::size_t>(1, c.solve_threads / 2);
  if (c.query_threads == 0 || c.query_threads > c.solve_threads) c.query_threads = c.solve_threads;
  return c;
}

namespace {

// Flags and variables by topic; each binds into `c`.
void addServingOptions(CLI::App& app, Config& c) {
  app.add_option("--host", c.host, "Bind address")->envname("HEATGEO_HOST")->capture_default_str();
  app.add_option("--port", c.port, "TCP port (0: any free port, printed at startup)")
      ->envname("HEATGEO_PORT")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  app.add_option("--data-dir", c.data_dir, "Directory holding the stored meshes")
      ->envname("HEATGEO_DATA_DIR")
      ->capture_default_str();
  app.add_option("--cache-mb", c.cache_mb, "Memory budget of prepared solvers, MiB")
      ->envname("HEATGEO_CACHE_MB")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--threads", c.threads, "HTTP worker threads (concurrent connections)")
      ->envname("HEATGEO_THREADS")
      ->check(CLI::Range(2, 4096))
      ->capture_default_str();
  app.add_option("--solve-threads", c.solve_threads,
                 "Threads of all queries together, and of all preparations together "
                 "(0: hardware threads)")
      ->envname("HEATGEO_SOLVE_THREADS")
      ->capture_default_str();
  app.add_option("--query-threads", c.query_threads,
                 "Most threads one query uses: as many as are free when it starts, at least "
                 "one (0: --solve-threads)")
      ->envname("HEATGEO_QUERY_THREADS")
      ->capture_default_str();
  app.add_option("--max-queue", c.max_queue, "Requests waiting for query threads before 503")
      ->envname("HEATGEO_MAX_QUEUE")
      ->capture_default_str();
}

void addLimitOptions(CLI::App& app, Config& c) {
  app.add_option("--max-upload-bytes", c.limits.max_upload_bytes,
                 "Largest mesh body, bytes after Content-Encoding is decoded")
      ->envname("HEATGEO_MAX_UPLOAD_BYTES")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-query-bytes", c.limits.max_query_bytes, "Largest query body, bytes")
      ->envname("HEATGEO_MAX_QUERY_BYTES")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-vertices", c.limits.max_vertices, "Most vertices in an uploaded mesh")
      ->envname("HEATGEO_MAX_VERTICES")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-sources", c.limits.max_sources, "Most sources (or targets) per set")
      ->envname("HEATGEO_MAX_SOURCES")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-path-targets", c.limits.max_path_targets, "Most targets per path query")
      ->envname("HEATGEO_MAX_PATH_TARGETS")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-batch", c.limits.max_batch, "Most source sets per query")
      ->envname("HEATGEO_MAX_BATCH")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--exact-max-vertices", c.limits.exact_max_vertices,
                 "Most vertices of a mesh queried with method exact")
      ->envname("HEATGEO_EXACT_MAX_VERTICES")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--exact-timeout-ms", c.limits.exact_timeout_ms,
                 "Milliseconds an exact query may compute before 504 exact_timeout")
      ->envname("HEATGEO_EXACT_TIMEOUT_MS")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--request-timeout", c.limits.request_timeout_s,
                 "Seconds a request may wait for query threads or a preparation")
      ->envname("HEATGEO_REQUEST_TIMEOUT")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

void addTableOptions(CLI::App& app, Config& c) {
  app.add_option("--max-nearest-points", c.limits.max_nearest_points,
                 "Most points per /nearest request")
      ->envname("HEATGEO_MAX_NEAREST_POINTS")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-table-rows", c.limits.max_table_rows, "Most sources (rows) per /table")
      ->envname("HEATGEO_MAX_TABLE_ROWS")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-table-cols", c.limits.max_table_cols, "Most targets (columns) per /table")
      ->envname("HEATGEO_MAX_TABLE_COLS")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-table-cells", c.limits.max_table_cells, "Most rows x columns per /table")
      ->envname("HEATGEO_MAX_TABLE_CELLS")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--table-chunk", c.limits.table_chunk, "Table rows solved together per chunk")
      ->envname("HEATGEO_TABLE_CHUNK")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

void addSocketOptions(CLI::App& app, Config& c) {
  app.add_option("--read-timeout", c.read_timeout_s, "Seconds a socket read may stall")
      ->envname("HEATGEO_READ_TIMEOUT")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--write-timeout", c.write_timeout_s, "Seconds a socket write may stall")
      ->envname("HEATGEO_WRITE_TIMEOUT")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--keep-alive-timeout", c.keep_alive_timeout_s,
                 "Seconds an idle keep-alive connection is kept")
      ->envname("HEATGEO_KEEP_ALIVE_TIMEOUT")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--keep-alive-max", c.keep_alive_max, "Requests per keep-alive connection")
      ->envname("HEATGEO_KEEP_ALIVE_MAX")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--drain-seconds", c.drain_seconds,
                 "After SIGTERM/SIGINT: seconds /readyz answers 503 while requests are served")
      ->envname("HEATGEO_DRAIN_SECONDS")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_option("--stop-timeout", c.stop_timeout_s,
                 "Seconds requests in flight may take once the listener is closed")
      ->envname("HEATGEO_STOP_TIMEOUT")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

void addClientOptions(CLI::App& app, Config& c, std::string& cors) {
  app.add_option("--cors-origins", cors, "Allowed CORS origins, comma-separated ('*': any)")
      ->envname("HEATGEO_CORS_ORIGINS");
  app.add_option("--web-root", c.web_root,
                 "Folder of the web viewer served at / (default: <exe>/../share/heatgeo/web, "
                 "else the build tree's)")
      ->envname("HEATGEO_WEB_ROOT");
  app.add_option("--log-level", c.log_level, "trace, debug, info, warn, error")
      ->envname("HEATGEO_LOG_LEVEL")
      ->capture_default_str();
  app.add_option("--api-keys", c.api_keys_file,
                 "JSON key file: clients, key hashes, roles, limits (re-read on SIGHUP); "
                 "unset: no authentication")
      ->envname("HEATGEO_API_KEYS");
  app.add_option("--tls-cert", c.tls_cert, "PEM certificate (chain): serve HTTPS")
      ->envname("HEATGEO_TLS_CERT");
  app.add_option("--tls-key", c.tls_key, "PEM private key of --tls-cert")
      ->envname("HEATGEO_TLS_KEY");
}

void addPoolOptions(CLI::App& app, Config& c) {
  app.add_option("--prepare-threads", c.prepare_threads,
                 "Preparations at once, on their own threads (0: half the solve threads)")
      ->envname("HEATGEO_PREPARE_THREADS")
      ->capture_default_str();
  app.add_option("--max-prepare-queue", c.max_prepare_queue,
                 "Preparations waiting for a thread before 503")
      ->envname("HEATGEO_MAX_PREPARE_QUEUE")
      ->capture_default_str();
  app.add_option("--prepare-nice", c.prepare_nice,
                 "Nice value added to the preparation threads (0..19)")
      ->envname("HEATGEO_PREPARE_NICE")
      ->check(CLI::Range(0, 19))
      ->capture_default_str();
  app.add_option("--batch-nice", c.batch_nice,
                 "Nice value added to the threads of batched queries (0..19)")
      ->envname("HEATGEO_BATCH_NICE")
      ->check(CLI::Range(0, 19))
      ->capture_default_str();
}

void addReplicaOptions(CLI::App& app, Config& c) {
  app.add_option("--replica-name", c.replica_name,
                 "This replica's name, sent as X-Heatgeo-Replica ([A-Za-z0-9._-], at most 64)")
      ->envname("HEATGEO_REPLICA_NAME")
      ->check(
          [](const std::string& v) -> std::string {
            const bool ok = !v.empty() && v.size() <= 64 &&
                            v.find_first_not_of(
                                "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                "0123456789._-") == std::string::npos;
            return ok ? "" : "a replica name is 1 to 64 of [A-Za-z0-9._-]";
          },
          "NAME");
  app.add_option("--balancer-url", c.balancer_url,
                 "http://host:port of the balancer: uploads have their owner prepare them there")
      ->envname("HEATGEO_BALANCER_URL")
      ->check(
          [](const std::string& v) -> std::string {
            return parseHttpUrl(v) ? "" : "expected http://host[:port]";
          },
          "URL");
  app.add_option("--balancer-timeout", c.balancer_timeout_s,
                 "Seconds an upload waits for its owner to prepare it before preparing it here")
      ->envname("HEATGEO_BALANCER_TIMEOUT")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

}  // namespace

std::optional<Config> parseConfig(int argc, char** argv, int& exit_code) {
  Config c;
  CLI::App app{"heatgeo-server: geodesic distances on triangle meshes over HTTP"};
  std::string cors;
  addServingOptions(app, c);
  addLimitOptions(app, c);
  addTableOptions(app, c);
  addSocketOptions(app, c);
  addClientOptions(app, c, cors);
  addPoolOptions(app, c);
  addReplicaOptions(app, c);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    exit_code = app.exit(e);
    return std::nullopt;
  }
  c.cors_origins = splitList(cors);
  c = normalized(std::move(c));
  if (c.tls_cert.empty() != c.tls_key.empty()) {
    std::fprintf(stderr, "--tls-cert and --tls-key go together\n");
    exit_code = 2;
    return std::nullopt;
  }
  exit_code = 0;
  return c;
}

}  // namespace heatgeo::server
