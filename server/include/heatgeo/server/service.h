// The service layer: the route table, the handlers (plain HttpRequest in,
// HttpResponse out: no sockets), and what every response gets on the way out
// (request ID, CORS, gzip, metrics, access log). http_server.cpp only moves
// bytes between cpp-httplib and this class.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "heatgeo/server/api_error.h"
#include "heatgeo/server/auth.h"
#include "heatgeo/server/config.h"
#include "heatgeo/server/fairness.h"
#include "heatgeo/server/http_types.h"
#include "heatgeo/server/metrics.h"
#include "heatgeo/server/namespaces.h"
#include "heatgeo/server/placement.h"
#include "heatgeo/server/quota.h"
#include "heatgeo/server/registry.h"
#include "heatgeo/server/requests.h"
#include "heatgeo/server/solver_cache.h"
#include "heatgeo/server/static_files.h"
#include "heatgeo/server/storage.h"

namespace heatgeo::server {

enum class RouteId {
  kHealthz,
  kReadyz,
  kMetrics,
  kOpenApi,
  kListMeshes,
  kUpload,
  kGetMesh,
  kDeleteMesh,
  kDistance,
  kGeometry,
  kPrepare,
};

struct RouteSpec {
  RouteId id;
  std::string_view method;
  std::string_view path_template;  // the metrics label, e.g. "/v1/meshes/{id}"
};

// The one table of routes.
const std::vector<RouteSpec>& routeTable();

struct RouteMatch {
  const RouteSpec* route = nullptr;  // null: no route for this method
  std::string path_template;         // "unmatched" when the path matches nothing
  std::vector<std::string> allowed;  // methods this path accepts (for 405 and CORS)
  std::map<std::string, std::string> params;
};
RouteMatch matchRoute(std::string_view method, std::string_view path);

// The client's X-Request-Id when it matches [A-Za-z0-9-]{1,64}, else a fresh one.
std::string requestIdFor(const std::optional<std::string>& client_value);

class Service {
 public:
  // Opens (creating) the data directory and loads the index of stored meshes;
  // loads the key file when one is configured (throws when it cannot).
  explicit Service(Config config);

  // Re-reads the key file (SIGHUP); on failure logs and keeps the old keys.
  // False when it failed or authentication is off.
  bool reloadKeys();
  bool authEnabled() const { return auth_ != nullptr; }

  // Routes and handles a request whose body has been read, and finishes the
  // response (see finish). Never throws.
  HttpResponse handle(HttpRequest& req, Clock::time_point received);

  // Before a body is read: authenticates the caller, charges its rate and
  // checks its role (and, for uploads, its concurrent uploads), so that a
  // refused request costs no body. Returns the finished refusal, or nullopt
  // (the principal is then kept in `req` for handle()).
  std::optional<HttpResponse> admit(HttpRequest& req, Clock::time_point received);

  // The largest body this method and path accept (0: none expected).
  std::uint64_t bodyLimit(std::string_view method, std::string_view path) const;

  // An error response with the standard body.
  static HttpResponse errorResponse(const ApiError& e);
  // Maps an exception (see toApiError), logging 5xx detail once with the request ID.
  HttpResponse exceptionResponse(std::exception_ptr ep, const HttpRequest& req);

  // Adds X-Request-Id, CORS headers and gzip; records metrics; writes the
  // access log line. Call exactly once per response.
  void finish(const HttpRequest& req, HttpResponse& res, std::string_view route_template,
              Clock::time_point received);

  void setReady(bool ready) { ready_ = ready; }
  void setDraining() { draining_ = true; }
  const Config& config() const { return config_; }
  Metrics& metrics() { return metrics_; }
  Registry& registry() { return registry_; }

  // Handlers, public for unit tests. `who` is the authenticated client; its
  // name is the namespace (local(): the auth-off single user).
  HttpResponse upload(const UploadRequest& req, const Principal& who = Principal::local());
  HttpResponse listMeshes(const Principal& who = Principal::local(), bool all = false);
  HttpResponse getMesh(const std::string& id, const Principal& who = Principal::local());
  HttpResponse deleteMesh(const std::string& id, const Principal& who = Principal::local());
  HttpResponse distance(const DistanceRequest& req, Clock::time_point received,
                        const Principal& who = Principal::local());
  HttpResponse geometry(const std::string& id, const Principal& who = Principal::local());
  HttpResponse healthz() const;
  HttpResponse readyz() const;
  HttpResponse metricsText() const;
  static HttpResponse openapi();
  HttpResponse prepare(const std::string& id, Clock::time_point received,
                       const Principal& who = Principal::local());

  // Replaces how uploads are placed (tests inject a fake; the constructor
  // makes the balancer client when --balancer-url is set).
  void setPlacement(std::unique_ptr<Placement> placement) { placement_ = std::move(placement); }

 private:
  HttpResponse route(HttpRequest& req, const RouteMatch& match, Clock::time_point received);
  // GET/HEAD of a path no route matches: a file of the web viewer, or 404.
  HttpResponse staticFile(const HttpRequest& req) const;
  HttpResponse preflight(const HttpRequest& req, const RouteMatch& match) const;
  bool originAllowed(const std::string& origin) const;
  Clock::time_point deadlineFrom(Clock::time_point start) const;
  // Who is calling, and whether they may call this route (401, 403, 429).
  // (Once authenticated before the body was read, only the role is checked.)
  Principal authorize(const HttpRequest& req, RouteId route, bool list_all);
  static Principal requireRole(const Principal& who, RouteId route, bool list_all);
  // The caller's mesh, or the same 404 as for an ID that never existed.
  MeshRef resolveOwn(const std::string& id, const Principal& who);
  HttpResponse distanceOn(const MeshRef& ref, const DistanceRequest& req,
                          Clock::time_point received, const Principal& who);
  nlohmann::json replicaName() const;  // --replica-name, or null
  // Behind a balancer (README, "Replicas"): asks the mesh's owner to prepare
  // a stored upload, or prepares it here when that call fails.
  HttpResponse placeUpload(const NamespacedUpload& out, const Principal& who,
                           const std::string& authorization, Clock::time_point start);
  HttpResponse uploadResponse(const NamespacedUpload& out, std::size_t bytes_held,
                              double prepare_ms, std::string_view placement,
                              const nlohmann::json& prepared_by) const;

  Config config_;
  Metrics metrics_;
  MeshStore store_;
  FairSlots cpu_;             // single-query slots, handed out round-robin per client
  PreparePool batch_pool_;    // batched queries
  PreparePool prepare_pool_;  // uploads and preparations
  SolverCache cache_;
  Registry registry_;
  Namespaces namespaces_;
  std::unique_ptr<Authenticator> auth_;  // null: authentication off
  RateLimiter rate_;
  ClientCounters prepares_;  // uploads in progress per client
  ClientCounters queries_;   // distance queries in progress per client
  StaticFiles web_;
  std::unique_ptr<Placement> placement_;  // null: uploads are prepared where they arrive
  std::atomic<bool> ready_{false};
  std::atomic<bool> draining_{false};
};

}  // namespace heatgeo::server
