#include "heatgeo/server/service.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <cmath>
#include <random>
#include <regex>
#include <thread>

#include "heatgeo/error.h"
#include "heatgeo/io.h"
#include "heatgeo/report.h"
#include "heatgeo/server/codec.h"
#include "heatgeo/server/json_out.h"

namespace heatgeo::server {

extern const std::string_view kOpenApiYaml;  // generated from proto/openapi.yaml

namespace {

using nlohmann::json;

double msBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

json reportJson(const core::MeshReport& r) {
  const auto& t = r.topology;
  return {{"format", core::formatName(r.format)},
          {"vertices", r.vertices},
          {"faces", r.faces},
          {"welded_vertices", r.welded_vertices},
          {"dropped_faces", r.dropped_faces},
          {"degenerate_faces", r.degenerate_faces},
          {"polygons_triangulated", r.polygons_triangulated},
          {"topology",
           {{"components", t.components},
            {"unreferenced_vertices", t.unreferenced_vertices},
            {"boundary_edges", t.boundary_edges},
            {"boundary_loops", t.boundary_loops},
            {"nonmanifold_edges", t.nonmanifold_edges},
            {"nonmanifold_vertices", t.nonmanifold_vertices},
            {"duplicate_faces", t.duplicate_faces}}},
          {"bbox", {{"min", r.bbox_min}, {"max", r.bbox_max}}},
          {"mean_edge_length", r.mean_edge_length}};
}

json optionsJson(const MeshOptions& o) {
  return {{"time_factor", o.time_factor},
          {"boundary", boundaryName(o.boundary)},
          {"laplacian", laplacianName(o.laplacian)}};
}

HttpResponse jsonResponse(int status, const json& body) {
  HttpResponse res;
  res.status = status;
  res.body = body.dump(-1, ' ', false, json::error_handler_t::replace);
  res.body.push_back('\n');
  return res;
}

std::string sanitizeForLog(std::string_view s) {
  std::string out;
  out.reserve(std::min<std::size_t>(s.size(), 256));
  for (char ch : s.substr(0, 256)) {
    const auto c = static_cast<unsigned char>(ch);
    out.push_back(c < 0x20 || c == 0x7f || c == '"' ? '?' : ch);
  }
  return out;
}

// Path templates as regexes, in table order.
struct CompiledRoute {
  std::regex pattern;
  std::string_view path_template;
  std::vector<std::string> param_names;
};

const std::vector<CompiledRoute>& compiledPaths() {
  static const std::vector<CompiledRoute> paths = [] {
    std::vector<CompiledRoute> out;
    std::vector<std::string_view> seen;
    for (const auto& r : routeTable()) {
      if (std::find(seen.begin(), seen.end(), r.path_template) != seen.end()) continue;
      seen.push_back(r.path_template);
      std::string re;
      std::vector<std::string> names;
      std::string_view t = r.path_template;
      for (std::size_t i = 0; i < t.size();) {
        if (t[i] == '{') {
          const auto close = t.find('}', i);
          names.emplace_back(t.substr(i + 1, close - i - 1));
          re += "([^/]+)";
          i = close + 1;
        } else {
          if (std::string_view(".+*?()[]^$|\\").find(t[i]) != std::string_view::npos) re += '\\';
          re += t[i++];
        }
      }
      out.push_back({std::regex(re), r.path_template, names});
    }
    return out;
  }();
  return paths;
}

}  // namespace

const std::vector<RouteSpec>& routeTable() {
  static const std::vector<RouteSpec> table{
      {RouteId::kHealthz, "GET", "/healthz"},
      {RouteId::kReadyz, "GET", "/readyz"},
      {RouteId::kMetrics, "GET", "/metrics"},
      {RouteId::kOpenApi, "GET", "/v1/openapi.yaml"},
      {RouteId::kListMeshes, "GET", "/v1/meshes"},
      {RouteId::kUpload, "POST", "/v1/meshes"},
      {RouteId::kGetMesh, "GET", "/v1/meshes/{id}"},
      {RouteId::kDeleteMesh, "DELETE", "/v1/meshes/{id}"},
      {RouteId::kDistance, "POST", "/v1/meshes/{id}/distance"},
      {RouteId::kGeometry, "GET", "/v1/meshes/{id}/geometry"},
      {RouteId::kPrepare, "POST", "/v1/meshes/{id}/prepare"},
  };
  return table;
}

RouteMatch matchRoute(std::string_view method, std::string_view path) {
  RouteMatch m;
  m.path_template = "unmatched";
  const std::string p(path);
  for (const auto& c : compiledPaths()) {
    std::smatch sm;
    if (!std::regex_match(p, sm, c.pattern)) continue;
    m.path_template = std::string(c.path_template);
    for (std::size_t i = 0; i < c.param_names.size(); ++i) m.params[c.param_names[i]] = sm[i + 1];
    const std::string_view head_as = method == "HEAD" ? std::string_view("GET") : method;
    for (const auto& r : routeTable()) {
      if (r.path_template != c.path_template) continue;
      m.allowed.emplace_back(r.method);
      if (r.method == head_as) m.route = &r;
    }
    break;
  }
  return m;
}

std::string requestIdFor(const std::optional<std::string>& client_value) {
  if (client_value && !client_value->empty() && client_value->size() <= 64) {
    bool ok = true;
    for (char ch : *client_value) {
      ok = ok && (std::isalnum(static_cast<unsigned char>(ch)) || ch == '-');
    }
    if (ok) return *client_value;
  }
  static const std::uint64_t prefix = [] {
    std::random_device rd;
    return (std::uint64_t{rd()} << 32) ^ rd();
  }();
  static std::atomic<std::uint64_t> counter{0};
  char buf[40];
  std::snprintf(buf, sizeof buf, "%012llx-%08llx",
                static_cast<unsigned long long>(prefix & 0xffffffffffffULL),
                static_cast<unsigned long long>(counter.fetch_add(1) & 0xffffffffULL));
  return buf;
}

namespace {

Config normalized(Config c) {
  if (c.solve_threads == 0) c.solve_threads = std::max(1u, std::thread::hardware_concurrency());
  if (c.prepare_threads == 0) c.prepare_threads = std::max<std::size_t>(1, c.solve_threads / 2);
  return c;
}

// Server-wide defaults for authenticated clients; the key file's "defaults"
// and "limits" override them (README, "Clients, keys and quotas").
ClientLimits builtinLimits(const Config& c) {
  ClientLimits d;
  d.max_meshes = 1000;
  d.max_stored_bytes = std::uint64_t{8} << 30;
  d.max_vertices = 0;  // the server's --max-vertices
  d.requests_per_second = 100;
  d.burst = 200;
  d.max_concurrent_prepares = 1;
  // No client may hold more than half of the query slots: another client's
  // query then finds a free slot instead of waiting behind a long batch.
  d.max_inflight_queries = std::max<std::size_t>(1, c.solve_threads / 2);
  return d;
}

}  // namespace

Service::Service(Config config)
    : config_(normalized(std::move(config))),
      store_(config_.data_dir),
      cpu_(config_.solve_threads, config_.max_queue),
      batch_pool_(config_.solve_threads, config_.max_queue, config_.batch_nice,
                  "too many queries in progress"),
      prepare_pool_(config_.prepare_threads, config_.max_prepare_queue, config_.prepare_nice),
      cache_(config_.cacheBytes(), &metrics_),
      registry_(
          store_, cache_,
          [this](const std::function<void()>& work, Clock::time_point deadline) {
            prepare_pool_.run(currentClient(), work, deadline);
          },
          &metrics_),
      namespaces_(config_.data_dir, registry_),
      web_(config_.web_root.empty() ? defaultWebRoot() : std::filesystem::path(config_.web_root)) {
  if (!config_.api_keys_file.empty()) {
    auth_ = std::make_unique<Authenticator>(config_.api_keys_file, builtinLimits(config_));
    const auto table = auth_->table();
    spdlog::info("authentication on: key_file={} keys={} clients={}", config_.api_keys_file,
                 table->keys(), table->clients());
  }
  if (!config_.balancer_url.empty()) {
    const auto endpoint = parseHttpUrl(config_.balancer_url);
    if (!endpoint) throw std::invalid_argument("bad --balancer-url " + config_.balancer_url);
    placement_ = makeBalancerPlacement(*endpoint, config_.balancer_timeout_s);
  }
  const auto cleaned = store_.cleanTemporaries(std::chrono::seconds(600));
  std::vector<std::string> skipped;
  const std::size_t n = registry_.loadIndex(&skipped);
  for (const auto& s : skipped) spdlog::warn("skipped stored mesh: {}", s);
  const std::size_t adopted = namespaces_.adoptUnheld();
  spdlog::info("data_dir={} meshes={} temporaries_removed={} adopted_by_local={}",
               store_.root().string(), n, cleaned, adopted);
  if (web_.root().empty()) {
    spdlog::warn("web_root={} not found: the viewer at / is off",
                 config_.web_root.empty() ? "(default)" : config_.web_root);
  } else {
    spdlog::info("web_root={}", web_.root().string());
  }
}

bool Service::reloadKeys() {
  if (!auth_) {
    spdlog::warn("SIGHUP: authentication is off, nothing to reload");
    return false;
  }
  std::string error;
  if (!auth_->reload(&error)) {
    spdlog::error("SIGHUP: key file not reloaded, keeping the previous keys: {}", error);
    return false;
  }
  const auto table = auth_->table();
  spdlog::info("SIGHUP: key file reloaded: keys={} clients={}", table->keys(), table->clients());
  return true;
}

Clock::time_point Service::deadlineFrom(Clock::time_point start) const {
  return start + std::chrono::duration_cast<Clock::duration>(
                     std::chrono::duration<double>(config_.limits.request_timeout_s));
}

std::uint64_t Service::bodyLimit(std::string_view method, std::string_view path) const {
  const auto m = matchRoute(method, path);
  if (m.route == nullptr) return 0;
  if (m.route->id == RouteId::kUpload) return config_.limits.max_upload_bytes;
  if (m.route->id == RouteId::kDistance) return config_.limits.max_query_bytes;
  return 0;
}

HttpResponse Service::errorResponse(const ApiError& e) {
  HttpResponse res;
  res.status = e.status();
  res.body = errorBody(e.code(), e.what());
  if (e.retryAfter() > 0) res.setHeader("Retry-After", std::to_string(e.retryAfter()));
  for (const auto& [name, value] : e.headers()) res.setHeader(name, value);
  return res;
}

HttpResponse Service::exceptionResponse(std::exception_ptr ep, const HttpRequest& req) {
  auto mapped = toApiError(ep);
  if (!mapped.internal_detail.empty()) {
    spdlog::error("request_id={} method={} path=\"{}\" status={} detail=\"{}\"", req.request_id,
                  req.method, sanitizeForLog(req.path), mapped.error.status(),
                  sanitizeForLog(mapped.internal_detail));
  }
  if (mapped.error.code() == codes::kOverloaded) metrics_.overloaded();
  return errorResponse(mapped.error);
}

HttpResponse Service::handle(HttpRequest& req, Clock::time_point received) {
  struct InFlight {
    Metrics& m;
    explicit InFlight(Metrics& metrics) : m(metrics) { m.setInFlight(+1); }
    ~InFlight() { m.setInFlight(-1); }
    InFlight(const InFlight&) = delete;
    InFlight& operator=(const InFlight&) = delete;
  } in_flight(metrics_);
  const RouteMatch match = matchRoute(req.method, req.path);
  HttpResponse res;
  try {
    res = route(req, match, received);
  } catch (...) {
    res = exceptionResponse(std::current_exception(), req);
  }
  finish(req, res, match.path_template, received);
  return res;
}

HttpResponse Service::route(HttpRequest& req, const RouteMatch& match, Clock::time_point received) {
  if (req.method == "OPTIONS" && !match.allowed.empty()) return preflight(req, match);
  if (match.allowed.empty()) {
    if (req.method == "GET" || req.method == "HEAD") return staticFile(req);
    throw notFound("no such endpoint: " + req.path);
  }
  if (match.route == nullptr) {
    std::string allow;
    for (const auto& m : match.allowed) allow += (allow.empty() ? "" : ", ") + m;
    HttpResponse res = errorResponse(ApiError(
        405, codes::kMethodNotAllowed, req.method + " is not allowed here; allowed: " + allow));
    res.setHeader("Allow",
                  allow + (allow.find("GET") != std::string::npos ? ", HEAD" : "") + ", OPTIONS");
    return res;
  }
  req.path_params = match.params;
  const RouteId rid = match.route->id;
  if (rid == RouteId::kHealthz) return healthz();
  if (rid == RouteId::kReadyz) return readyz();
  if (rid == RouteId::kMetrics) return metricsText();
  if (rid == RouteId::kOpenApi) return openapi();

  // Authentication, the rate, then the role, then ownership, and only then
  // the body: a foreign mesh ID must not be told apart from an unknown one by
  // any status that depends on the ID.
  // ?all= other than false/0 asks for every client's meshes (admin only); a
  // value that is not a boolean is 400, once the caller may ask at all.
  bool list_all = false;
  std::optional<std::string> bad_all;
  if (rid == RouteId::kListMeshes) {
    for (auto [it, end] = req.query.equal_range("all"); it != end; ++it) {
      const std::string& v = it->second;
      if (v == "false" || v == "0") continue;
      list_all = true;
      if (v != "true" && v != "1") bad_all = v;
    }
  }
  const Principal who = authorize(req, rid, list_all);
  ClientScope scope(who.name);
  if (bad_all) throw badRequest("all: expected true or false, got '" + *bad_all + "'");
  switch (rid) {
    case RouteId::kListMeshes:
      return listMeshes(who, list_all);
    case RouteId::kUpload:
      return upload(parseUploadRequest(req), who);
    case RouteId::kGetMesh:
      return getMesh(req.path_params.at("id"), who);
    case RouteId::kDeleteMesh:
      return deleteMesh(req.path_params.at("id"), who);
    case RouteId::kDistance: {
      const MeshRef ref = resolveOwn(req.path_params.at("id"), who);
      return distanceOn(ref, parseDistanceRequest(req, config_.limits), received, who);
    }
    case RouteId::kGeometry:
      return geometry(req.path_params.at("id"), who);
    case RouteId::kPrepare:
      return prepare(req.path_params.at("id"), received, who);
    default:
      break;
  }
  throw std::logic_error("unhandled route");
}

std::optional<HttpResponse> Service::admit(HttpRequest& req, Clock::time_point received) {
  if (!auth_) return std::nullopt;
  const RouteMatch match = matchRoute(req.method, req.path);
  if (match.route == nullptr) return std::nullopt;
  const RouteId rid = match.route->id;
  if (rid != RouteId::kUpload && rid != RouteId::kDistance) return std::nullopt;
  HttpResponse res;
  try {
    auto who = std::make_shared<const Principal>(authorize(req, rid, false));
    const std::size_t limit = who->limits.max_concurrent_prepares;
    if (rid == RouteId::kUpload && limit != 0 && prepares_.current(who->name) >= limit) {
      throw ApiError(429, codes::kConcurrencyLimit,
                     "this client already has " + std::to_string(limit) +
                         " upload(s) in progress (max_concurrent_prepares)")
          .withRetryAfter(1);
    }
    req.principal = std::move(who);
    return std::nullopt;
  } catch (...) {
    res = exceptionResponse(std::current_exception(), req);
  }
  finish(req, res, match.path_template, received);
  return res;
}

Principal Service::authorize(const HttpRequest& req, RouteId route, bool list_all) {
  if (!auth_) return Principal::local();
  if (req.principal) return requireRole(*req.principal, route, list_all);
  const auto header = req.header("authorization");
  if (!header) {
    throw ApiError(401, codes::kUnauthorized,
                   "an API key is required: send Authorization: Bearer <key>")
        .withHeader("WWW-Authenticate", "Bearer realm=\"heatgeo\"");
  }
  const auto token = bearerToken(*header);
  std::optional<Principal> who;
  if (token) who = auth_->table()->authenticate(*token);
  if (!who) {
    throw ApiError(401, codes::kUnauthorized, "the API key is not valid")
        .withHeader("WWW-Authenticate", "Bearer realm=\"heatgeo\", error=\"invalid_token\"");
  }
  if (auto wait = rate_.take(who->name, who->limits.requests_per_second, who->limits.burst)) {
    char rate[32];
    std::snprintf(rate, sizeof rate, "%g", who->limits.requests_per_second);
    throw ApiError(429, codes::kRateLimited,
                   std::string("over this client's rate limit of ") + rate +
                       " requests per second (requests_per_second)")
        .withRetryAfter(std::max(1, static_cast<int>(std::ceil(*wait))));
  }
  return requireRole(*who, route, list_all);
}

Principal Service::requireRole(const Principal& who, RouteId route, bool list_all) {
  Role needed = Role::kRead;
  std::string_view action = "query meshes";
  if (route == RouteId::kUpload) {
    needed = Role::kWrite;
    action = "upload meshes";
  } else if (route == RouteId::kDeleteMesh) {
    needed = Role::kWrite;
    action = "delete meshes";
  } else if (route == RouteId::kListMeshes && list_all) {
    needed = Role::kAdmin;
    action = "list every client's meshes";
  }
  if (who.role < needed) {
    throw ApiError(403, codes::kForbidden,
                   "a key with role '" + std::string(roleName(who.role)) + "' may not " +
                       std::string(action) + " (needs '" + std::string(roleName(needed)) + "')");
  }
  return who;
}

MeshRef Service::resolveOwn(const std::string& id, const Principal& who) {
  auto ref = namespaces_.resolve(who.name, id);
  if (!ref) {
    // Perhaps deleted through another replica sharing the directory: if so,
    // release its solver here now rather than at eviction (README, "Replicas").
    registry_.dropDeleted();
    throw notFound("no mesh with id " + id);
  }
  return *ref;
}

HttpResponse Service::staticFile(const HttpRequest& req) const {
  if (auto file = web_.serve(req.path, req.header("if-none-match"))) return std::move(*file);
  if (web_.root().empty() && (req.path == "/" || req.path == "/index.html")) {
    throw notFound(
        "the web viewer is not installed here: build the heatgeo_web target or pass --web-root");
  }
  throw notFound("no such endpoint: " + req.path);
}

HttpResponse Service::preflight(const HttpRequest& req, const RouteMatch& match) const {
  HttpResponse res;
  res.status = 204;
  res.content_type.clear();
  std::string allow;
  for (const auto& m : match.allowed) allow += m + ", ";
  if (allow.find("GET") != std::string::npos) allow += "HEAD, ";
  allow += "OPTIONS";
  res.setHeader("Allow", allow);
  const auto origin = req.header("origin");
  if (origin && originAllowed(*origin) && req.header("access-control-request-method")) {
    res.setHeader("Access-Control-Allow-Methods", allow);
    res.setHeader("Access-Control-Allow-Headers",
                  "Authorization, Content-Type, Accept, Accept-Encoding, Content-Encoding, "
                  "X-Request-Id");
    res.setHeader("Access-Control-Max-Age", "600");
  }
  return res;
}

bool Service::originAllowed(const std::string& origin) const {
  for (const auto& o : config_.cors_origins) {
    if (o == "*" || o == origin) return true;
  }
  return false;
}

void Service::finish(const HttpRequest& req, HttpResponse& res, std::string_view route_template,
                     Clock::time_point received) {
  res.setHeader("X-Request-Id", req.request_id);
  if (!config_.replica_name.empty()) res.setHeader("X-Heatgeo-Replica", config_.replica_name);
  if (auto origin = req.header("origin"); origin && originAllowed(*origin)) {
    const bool any = std::find(config_.cors_origins.begin(), config_.cors_origins.end(), "*") !=
                     config_.cors_origins.end();
    res.setHeader("Access-Control-Allow-Origin", any ? "*" : *origin);
    if (!any) res.setHeader("Vary", "Origin");
    res.setHeader("Access-Control-Expose-Headers",
                  "X-Request-Id, Retry-After, Location, WWW-Authenticate, X-Heatgeo-Count, "
                  "X-Heatgeo-Fields, X-Heatgeo-Max-Distance, X-Heatgeo-Replica");
  }
  if (res.body.size() >= 1024 && !res.header("Content-Encoding") && req.method != "HEAD") {
    if (auto ae = req.header("accept-encoding"); ae && acceptsGzip(*ae)) {
      res.body = gzipCompress(res.body);
      res.setHeader("Content-Encoding", "gzip");
      auto vary = res.header("Vary");
      res.setHeader("Vary", vary ? *vary + ", Accept-Encoding" : "Accept-Encoding");
    }
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - received).count();
  metrics_.observeRequest(route_template, req.method, res.status, seconds);
  spdlog::info(
      "request_id={} remote={} method={} path=\"{}\" route={} status={} bytes_in={} "
      "bytes_out={} duration_ms={:.3f}",
      req.request_id, req.remote.empty() ? "-" : req.remote, sanitizeForLog(req.method),
      sanitizeForLog(req.path), route_template, res.status, req.body.size(), res.body.size(),
      seconds * 1e3);
}

// ---- handlers ----

HttpResponse Service::upload(const UploadRequest& req, const Principal& who) {
  const auto start = Clock::now();
  const auto deadline = deadlineFrom(start);
  const ClientLimits& quota = who.limits;
  if (!prepares_.tryEnter(who.name, quota.max_concurrent_prepares)) {
    throw ApiError(429, codes::kConcurrencyLimit,
                   "this client already has " + std::to_string(quota.max_concurrent_prepares) +
                       " upload(s) in progress (max_concurrent_prepares)")
        .withRetryAfter(1);
  }
  ClientCounters::Guard in_progress(prepares_, who.name);
  NamespacedUpload out;
  // Parsing, hashing and preparing all run in the prepare pool: a client
  // uploading large meshes spends pool time at low priority, not the CPU
  // that other clients' queries need.
  prepare_pool_.run(
      who.name,
      [&] {
        core::ReadLimits limits;
        limits.max_bytes = config_.limits.max_upload_bytes;
        limits.max_vertices = config_.limits.max_vertices;
        limits.max_faces =
            std::min<std::uint64_t>(limits.max_faces, 4 * config_.limits.max_vertices);
        auto parsed = core::readMesh(req.body, req.format, limits);
        const std::size_t nv = parsed.mesh.numVertices();
        if (quota.max_vertices != 0 && nv > quota.max_vertices) {
          throw ApiError(413, codes::kQuotaExceeded,
                         "the mesh has " + std::to_string(nv) + " vertices, over this client's " +
                             "limit of " + std::to_string(quota.max_vertices) +
                             " vertices per mesh (max_vertices)");
        }
        const json report = reportJson(core::makeReport(parsed.mesh, parsed.stats));
        auto admit = [&](std::uint64_t stored_bytes) {
          if (quota.max_meshes == 0 && quota.max_stored_bytes == 0) return;
          const auto used = namespaces_.usage(who.name);
          if (quota.max_meshes != 0 && used.meshes + 1 > quota.max_meshes) {
            throw ApiError(413, codes::kQuotaExceeded,
                           "this client holds " + std::to_string(used.meshes) +
                               " meshes, its limit (max_meshes); delete some first");
          }
          if (quota.max_stored_bytes != 0 &&
              used.stored_bytes + stored_bytes > quota.max_stored_bytes) {
            throw ApiError(413, codes::kQuotaExceeded,
                           "storing this mesh (" + std::to_string(stored_bytes) +
                               " bytes) would take this client to " +
                               std::to_string(used.stored_bytes + stored_bytes) +
                               " bytes, over its limit of " +
                               std::to_string(quota.max_stored_bytes) + " (max_stored_bytes)");
          }
        };
        // Behind a balancer the owner prepares it (placeUpload, below): here
        // it is only stored.
        out = namespaces_.upload(who.name, parsed.mesh, req.options, report, deadline, admit,
                                 /*prepare=*/!placement_);
      },
      deadline);
  // Outside the prepare pool: the owner may be this very replica, whose
  // prepare endpoint then needs a pool thread of its own.
  if (placement_) return placeUpload(out, who, req.authorization, start);
  // content.created: this upload stored the blob, and so prepared it.
  if (out.content.created) metrics_.observePlacement("local");
  return uploadResponse(out, out.content.bytes_held, out.content.prepare_ms,
                        out.content.created ? "local" : "none",
                        out.content.created ? replicaName() : json());
}

HttpResponse Service::uploadResponse(const NamespacedUpload& out, std::size_t bytes_held,
                                     double prepare_ms, std::string_view placement,
                                     const json& prepared_by) const {
  const StoredMeta& meta = out.content.meta;
  json body{{"id", out.ref.id},
            {"created", out.created},
            {"options", optionsJson(meta.options)},
            {"vertices", meta.vertices},
            {"faces", meta.faces},
            {"report", meta.report},
            {"stored_bytes", meta.mesh_bytes},
            {"bytes_held", bytes_held},
            {"prepare_ms", prepare_ms},
            {"placement", placement},
            {"prepared_by", prepared_by}};
  HttpResponse res = jsonResponse(out.created ? 201 : 200, body);
  res.setHeader("Location", "/v1/meshes/" + out.ref.id);
  return res;
}

namespace {
json cacheJson(SolverCache& cache, const std::string& id) {
  const auto state = cache.state(id);
  const auto bytes = cache.bytesOf(id);
  return {{"state", state == SolverCache::State::kCached    ? "cached"
                    : state == SolverCache::State::kLoading ? "preparing"
                                                            : "on_disk"},
          {"bytes_held", bytes ? json(*bytes) : json(nullptr)}};
}
}  // namespace

HttpResponse Service::listMeshes(const Principal& who, bool all) {
  registry_.dropDeleted();  // the listing is what other replicas left
  json items = json::array();
  for (const auto& r : all ? namespaces_.listAll() : namespaces_.list(who.name)) {
    const auto meta = registry_.find(r.content_id);
    if (!meta) continue;  // removed meanwhile
    json item{{"id", r.id},
              {"vertices", meta->vertices},
              {"faces", meta->faces},
              {"options", optionsJson(meta->options)},
              {"created_at", r.created_at},
              {"cache", cacheJson(cache_, r.content_id)}};
    if (all) item["owner"] = r.owner;
    items.push_back(std::move(item));
  }
  const auto count = items.size();
  return jsonResponse(200, {{"meshes", std::move(items)},
                            {"count", count},
                            {"cache",
                             {{"bytes_held", cache_.bytesHeld()},
                              {"budget_bytes", cache_.budget()},
                              {"entries", cache_.entries()}}}});
}

HttpResponse Service::getMesh(const std::string& id, const Principal& who) {
  const MeshRef ref = resolveOwn(id, who);
  auto meta = registry_.find(ref.content_id);
  if (!meta) throw notFound("no mesh with id " + id);
  return jsonResponse(200, {{"id", ref.id},
                            {"vertices", meta->vertices},
                            {"faces", meta->faces},
                            {"options", optionsJson(meta->options)},
                            {"report", meta->report},
                            {"stored_bytes", meta->mesh_bytes},
                            {"created_at", ref.created_at},
                            {"cache", cacheJson(cache_, ref.content_id)}});
}

HttpResponse Service::deleteMesh(const std::string& id, const Principal& who) {
  if (!namespaces_.remove(who.name, id)) throw notFound("no mesh with id " + id);
  HttpResponse res;
  res.status = 204;
  res.content_type.clear();
  return res;
}

HttpResponse Service::distance(const DistanceRequest& req, Clock::time_point received,
                               const Principal& who) {
  return distanceOn(resolveOwn(req.mesh_id, who), req, received, who);
}

HttpResponse Service::distanceOn(const MeshRef& ref, const DistanceRequest& req,
                                 Clock::time_point received, const Principal& who) {
  const auto deadline = deadlineFrom(received);
  const std::size_t inflight = who.limits.max_inflight_queries;
  if (!queries_.tryEnter(who.name, inflight)) {
    throw ApiError(429, codes::kConcurrencyLimit,
                   "this client already has " + std::to_string(inflight) +
                       " queries in progress (max_inflight_queries)")
        .withRetryAfter(1);
  }
  ClientCounters::Guard in_progress(queries_, who.name);
  SolverCache::Lookup lookup;
  try {
    lookup = registry_.solver(ref.content_id, deadline);
  } catch (const ApiError& e) {
    if (e.status() == 404) throw notFound("no mesh with id " + ref.id);
    throw;
  }
  const core::HeatSolver& solver = *lookup.solver;
  for (const auto& set : req.sets) solver.checkSources(set);
  for (std::size_t i = 0; i < req.targets.size(); ++i) {
    const auto& t = req.targets[i];
    const bool bad = t.kind == core::Source::Kind::kVertex ? t.vertex >= solver.numVertices()
                                                           : t.point.face >= solver.numFaces();
    if (bad) {
      throw ApiError(422, core::errorCodeName(core::ErrorCode::kOutOfRange),
                     "targets[" + std::to_string(i) + "]: " +
                         (t.kind == core::Source::Kind::kVertex
                              ? "vertex " + std::to_string(t.vertex) + " is out of range (" +
                                    std::to_string(solver.numVertices()) + " vertices)"
                              : "face " + std::to_string(t.point.face) + " is out of range (" +
                                    std::to_string(solver.numFaces()) + " faces)"));
    }
  }

  const auto queued = Clock::now();
  std::vector<std::vector<double>> fields;
  Clock::time_point solve_start;
  Clock::time_point solve_end;
  auto solve = [&] {
    solve_start = Clock::now();
    if (req.batched) {
      fields = solver.distanceBatch(req.sets);
    } else {
      fields.push_back(solver.distance(req.sets.front()));
    }
    solve_end = Clock::now();
  };
  if (req.sets.size() > 1) {
    // Bulk work: its own threads, at a lower priority than single queries.
    batch_pool_.run(who.name, solve, deadline);
  } else {
    if (!cpu_.acquire(who.name, deadline)) {
      metrics_.overloaded();
      throw overloaded("too many queries in progress");
    }
    FairSlots::Guard guard(cpu_);
    solve();
  }
  if (req.has_targets) {
    for (auto& field : fields) {
      std::vector<double> at;
      at.reserve(req.targets.size());
      for (const auto& t : req.targets) {
        at.push_back(t.kind == core::Source::Kind::kVertex ? field[t.vertex]
                                                           : solver.evaluate(field, t.point));
      }
      field = std::move(at);
    }
  }

  const std::size_t count = fields.front().size();
  HttpResponse res;
  res.status = 200;
  const double queue_ms = msBetween(queued, solve_start);
  const double solve_ms = msBetween(solve_start, solve_end);
  if (req.binary) {
    res.content_type = "application/octet-stream";
    res.body.reserve(4 * count * fields.size());
    std::string maxes;
    for (const auto& f : fields) {
      appendFloat32Le(res.body, f);
      if (!maxes.empty()) maxes += ',';
      const double mx = maxFinite(f);
      std::string num;
      appendNumber(num, mx);
      maxes += num;
    }
    res.setHeader("X-Heatgeo-Count", std::to_string(count));
    res.setHeader("X-Heatgeo-Fields", std::to_string(fields.size()));
    res.setHeader("X-Heatgeo-Max-Distance", maxes);
    res.setHeader("X-Heatgeo-Solve-Ms", std::to_string(solve_ms));
    res.setHeader("X-Heatgeo-Cache", lookup.hit ? "hit" : "miss");
    return res;
  }
  std::string& out = res.body;
  out.reserve(64 + fields.size() * (count * 20 + 64));
  out += "{\"id\":";
  appendString(out, ref.id);
  out += ",\"vertices\":" + std::to_string(solver.numVertices());
  out += ",\"count\":" + std::to_string(count);
  auto appendField = [&out](const std::vector<double>& f) {
    out += "\"distances\":";
    appendNumberArray(out, f);
    out += ",\"max_distance\":";
    appendNumber(out, maxFinite(f));
  };
  if (req.batched) {
    out += ",\"fields\":[";
    for (std::size_t k = 0; k < fields.size(); ++k) {
      out += k == 0 ? "{" : ",{";
      appendField(fields[k]);
      out += "}";
    }
    out += "]";
  } else {
    out += ",";
    appendField(fields.front());
  }
  out += ",\"cache\":";
  out += lookup.hit ? "\"hit\"" : "\"miss\"";
  out += ",\"timing\":{\"prepare_ms\":";
  appendNumber(out, lookup.wait_ms);
  out += ",\"queue_ms\":";
  appendNumber(out, queue_ms);
  out += ",\"solve_ms\":";
  appendNumber(out, solve_ms);
  out += ",\"total_ms\":";
  appendNumber(out, msBetween(received, Clock::now()));
  out += "}}\n";
  return res;
}

HttpResponse Service::geometry(const std::string& id, const Principal& who) {
  const MeshRef ref = resolveOwn(id, who);
  std::string bytes;
  try {
    bytes = store_.readMesh(ref.content_id);
  } catch (const core::Error&) {
    if (!namespaces_.resolve(who.name, id)) throw notFound("no mesh with id " + id);  // deleted
    throw;
  }
  HttpResponse res;
  res.content_type = "application/octet-stream";
  res.body = encodeRawFloat32(meshFromCanonicalBytes(bytes));
  // An ID names fixed content (owner and content hash), so the browser may
  // keep it; private, since with authentication it is one client's.
  res.setHeader("Cache-Control", "private, max-age=31536000, immutable");
  return res;
}

HttpResponse Service::healthz() const {
  return jsonResponse(200, {{"status", "alive"}});
}

HttpResponse Service::readyz() const {
  if (draining_) {
    return errorResponse(ApiError(503, codes::kUnavailable, "shutting down"));
  }
  if (!ready_) return errorResponse(ApiError(503, codes::kUnavailable, "starting"));
  return jsonResponse(200, {{"status", "ready"}});
}

HttpResponse Service::metricsText() const {
  HttpResponse res;
  res.content_type = "text/plain; version=0.0.4";
  res.body = metrics_.serialize();
  return res;
}

HttpResponse Service::openapi() {
  HttpResponse res;
  res.content_type = "application/yaml";
  res.body = std::string(kOpenApiYaml);
  return res;
}

// ---- replicas (README, "Replicas") ----

json Service::replicaName() const {
  return config_.replica_name.empty() ? json() : json(config_.replica_name);
}

HttpResponse Service::placeUpload(const NamespacedUpload& out, const Principal& who,
                                  const std::string& authorization, Clock::time_point start) {
  // Stored first, so that the owner (any replica) can read it from the shared
  // directory; acknowledged only once it is prepared, on the owner or here.
  // The call carries the client's own Authorization: the owner resolves the
  // ID in the same namespace, with the same key.
  const RemotePrepare remote = placement_->prepare(out.ref.id, authorization);
  switch (remote.outcome) {
    case RemotePrepare::Outcome::kPrepared: {
      metrics_.observePlacement("owner");
      const json& b = remote.body;
      return uploadResponse(out, b["bytes_held"].get<std::size_t>(), b["prepare_ms"].get<double>(),
                            "owner", b.contains("replica") ? b["replica"] : json());
    }
    case RemotePrepare::Outcome::kRefused:
      // The owner cannot prepare this mesh (too large for the cache budget,
      // a failed factorization): an upload that is refused keeps nothing.
      if (out.created) namespaces_.remove(who.name, out.ref.id);
      return jsonResponse(remote.status, remote.body);
    case RemotePrepare::Outcome::kFailed:
      break;
  }
  spdlog::warn("mesh={} placement=fallback reason=\"{}\": preparing on this replica", out.ref.id,
               sanitizeForLog(remote.detail));
  metrics_.observePlacement("fallback");
  SolverCache::Lookup lookup;
  try {
    lookup = registry_.solver(out.ref.content_id, deadlineFrom(start), "fallback");
  } catch (const core::Error& e) {
    // A mesh that cannot be prepared is not kept. Anything else (503, I/O)
    // leaves it stored: another upload of it may already be acknowledged.
    const bool unusable =
        e.code() == core::ErrorCode::kSolverFailure || e.code() == core::ErrorCode::kInvalidMesh;
    if (out.created && unusable) namespaces_.remove(who.name, out.ref.id);
    throw;
  }
  const std::size_t bytes = lookup.solver->bytesHeld();
  if (bytes > cache_.budget()) {
    if (out.created) namespaces_.remove(who.name, out.ref.id);
    throw tooLargeForCache(bytes, cache_.budget());
  }
  return uploadResponse(out, bytes, lookup.wait_ms, "fallback", replicaName());
}

HttpResponse Service::prepare(const std::string& id, Clock::time_point received,
                              const Principal& who) {
  // Never forwards: whoever the balancer sends this to prepares, so a
  // misrouted call costs one preparation, not a loop.
  const MeshRef ref = resolveOwn(id, who);
  SolverCache::Lookup lookup;
  try {
    lookup = registry_.solver(ref.content_id, deadlineFrom(received), "prepare");
  } catch (const ApiError& e) {
    if (e.status() == 404) throw notFound("no mesh with id " + id);  // deleted meanwhile
    throw;
  }
  const std::size_t bytes = lookup.solver->bytesHeld();
  if (bytes > cache_.budget()) throw tooLargeForCache(bytes, cache_.budget());
  return jsonResponse(200, {{"id", ref.id},
                            {"cache", lookup.hit ? "hit" : "miss"},
                            {"bytes_held", bytes},
                            {"prepare_ms", lookup.wait_ms},
                            {"replica", replicaName()}});
}

}  // namespace heatgeo::server
