#include "heatgeo/server/service.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>

#include "heatgeo/server/domain_error.h"

namespace heatgeo::server {

namespace {

// Server-wide defaults for authenticated clients; the key file's "defaults"
// and "limits" override them (docs/security.md).
ClientLimits builtinLimits(const Config& c) {
  ClientLimits d;
  d.max_meshes = 1000;
  d.max_stored_bytes = std::uint64_t{8} << 30;
  d.max_vertices = 0;  // the server's --max-vertices
  d.requests_per_second = 100;
  d.burst = 200;
  d.max_concurrent_prepares = 1;
  // No client may have more queries in progress than half the solve
  // threads, so one client's burst cannot fill the budget's queue; the
  // budget serves the clients that wait in turn.
  d.max_inflight_queries = std::max<std::size_t>(1, c.solve_threads / 2);
  return d;
}

}  // namespace

Service::Service(Config config, FileOps ops)
    : ctx_(std::move(config), std::move(ops)),
      encoder_(ctx_.config, ctx_.metrics),
      uploads_(ctx_),
      queries_(ctx_),
      paths_(ctx_),
      tables_(ctx_),
      admin_(ctx_),
      web_(ctx_.config.web_root.empty() ? defaultWebRoot()
                                        : std::filesystem::path(ctx_.config.web_root)) {
  const Config& cfg = ctx_.config;
  if (!cfg.api_keys_file.empty()) {
    auth_ = std::make_unique<Authenticator>(cfg.api_keys_file, builtinLimits(cfg));
    const auto table = auth_->table();
    spdlog::info("authentication on: key_file={} keys={} clients={}", cfg.api_keys_file,
                 table->keys(), table->clients());
  }
  const auto cleaned = ctx_.store.cleanTemporaries(std::chrono::seconds(600));
  std::vector<std::string> skipped;
  const std::size_t n = ctx_.registry.loadIndex(&skipped);
  for (const auto& s : skipped) spdlog::warn("skipped stored mesh: {}", s);
  const std::size_t adopted = ctx_.namespaces.adoptUnheld();
  spdlog::info("data_dir={} meshes={} temporaries_removed={} adopted_by_local={}",
               ctx_.store.root().string(), n, cleaned, adopted);
  if (web_.root().empty()) {
    spdlog::warn("web_root={} not found: the viewer at / is off",
                 cfg.web_root.empty() ? "(default)" : cfg.web_root);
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

std::uint64_t Service::bodyLimit(std::string_view method, std::string_view path) const {
  const auto m = matchRoute(method, path);
  if (m.route == nullptr) return 0;
  if (m.route->id == RouteId::kUpload) return ctx_.config.limits.max_upload_bytes;
  if (m.route->id == RouteId::kDistance || m.route->id == RouteId::kNearest ||
      m.route->id == RouteId::kTable || m.route->id == RouteId::kPath) {
    return ctx_.config.limits.max_query_bytes;
  }
  return 0;
}

HttpResponse Service::handle(HttpRequest& req, Clock::time_point received) {
  struct InFlight {
    Metrics& m;
    explicit InFlight(Metrics& metrics) : m(metrics) { m.setInFlight(+1); }
    ~InFlight() { m.setInFlight(-1); }
    InFlight(const InFlight&) = delete;
    InFlight& operator=(const InFlight&) = delete;
  } in_flight(ctx_.metrics);
  const RouteMatch match = matchRoute(req.method, req.path);
  HttpResponse res;
  try {
    res = route(req, match, received);
  } catch (...) {
    res = encoder_.exceptionResponse(std::current_exception(), req);
  }
  encoder_.finish(req, res, match.path_template, received);
  return res;
}

HttpResponse Service::route(HttpRequest& req, const RouteMatch& match, Clock::time_point received) {
  if (req.method == "OPTIONS" && !match.allowed.empty()) return encoder_.preflight(req, match);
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
  if (rid == RouteId::kHealthz) return admin_.healthz();
  if (rid == RouteId::kReadyz) return admin_.readyz();
  if (rid == RouteId::kMetrics) return admin_.metricsText();
  if (rid == RouteId::kOpenApi) return AdminService::openapi();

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
  if (bad_all) throw badRequest("all: expected true or false, got '" + *bad_all + "'");
  switch (rid) {
    case RouteId::kListMeshes:
      return admin_.listMeshes(who, list_all);
    case RouteId::kUpload:
      return uploads_.handle(parseUploadRequest(req), who);
    case RouteId::kGetMesh:
      return admin_.getMesh(req.path_params.at("id"), who);
    case RouteId::kDeleteMesh:
      return admin_.deleteMesh(req.path_params.at("id"), who);
    case RouteId::kDistance: {
      // Ownership before the body: a foreign ID must look unknown whatever the body says.
      const MeshRef ref = ctx_.resolveOwn(req.path_params.at("id"), who);
      return queries_.handleOn(ref, parseDistanceRequest(req, ctx_.config.limits), received, who);
    }
    case RouteId::kGeometry:
      return admin_.geometry(req.path_params.at("id"), who);
    case RouteId::kPrepare:
      return admin_.prepare(req.path_params.at("id"), received, who);
    case RouteId::kPath: {
      const MeshRef ref = ctx_.resolveOwn(req.path_params.at("id"), who);
      return paths_.handleOn(ref, parsePathRequest(req, ctx_.config.limits), received, who);
    }
    case RouteId::kNearest: {
      const MeshRef ref = ctx_.resolveOwn(req.path_params.at("id"), who);
      return tables_.nearest(ref, parseNearestRequest(req, ctx_.config.limits), received, who);
    }
    case RouteId::kTable: {
      const MeshRef ref = ctx_.resolveOwn(req.path_params.at("id"), who);
      return tables_.table(ref, parseTableRequest(req, ctx_.config.limits), received, who);
    }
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
  if (rid != RouteId::kUpload && rid != RouteId::kDistance && rid != RouteId::kNearest &&
      rid != RouteId::kTable && rid != RouteId::kPath) {
    return std::nullopt;
  }
  HttpResponse res;
  try {
    auto who = std::make_shared<const Principal>(authorize(req, rid, false));
    const std::size_t limit = who->limits.max_concurrent_prepares;
    if (rid == RouteId::kUpload && limit != 0 && ctx_.prepares.current(who->name) >= limit) {
      throw DomainError(Fault::kConcurrencyLimit,
                        "this client already has " + std::to_string(limit) +
                            " upload(s) in progress (max_concurrent_prepares)");
    }
    req.principal = std::move(who);
    return std::nullopt;
  } catch (...) {
    res = encoder_.exceptionResponse(std::current_exception(), req);
  }
  encoder_.finish(req, res, match.path_template, received);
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
    throw DomainError(Fault::kRateLimited,
                      std::string("over this client's rate limit of ") + rate +
                          " requests per second (requests_per_second)",
                      *wait);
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

HttpResponse Service::staticFile(const HttpRequest& req) const {
  if (auto file = web_.serve(req.path, req.header("if-none-match"))) return std::move(*file);
  if (web_.root().empty() && (req.path == "/" || req.path == "/index.html")) {
    throw notFound(
        "the web viewer is not installed here: build the heatgeo_web target or pass --web-root");
  }
  throw notFound("no such endpoint: " + req.path);
}

}  // namespace heatgeo::server
