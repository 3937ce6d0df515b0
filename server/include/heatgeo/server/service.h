// The service: the route table's dispatcher. It turns a plain HttpRequest
// into a typed request, checks who may call the route, hands the request to
// the endpoint group that owns it (UploadService, QueryService,
// AdminService) and finishes the response (ResponseEncoder). No sockets:
// http_server.cpp only moves bytes between cpp-httplib and this class.
#pragma once

#include <cstdint>
#include <exception>
#include <memory>
#include <optional>
#include <string_view>

#include "heatgeo/server/admin_service.h"
#include "heatgeo/server/api_error.h"
#include "heatgeo/server/auth.h"
#include "heatgeo/server/config.h"
#include "heatgeo/server/file_io.h"
#include "heatgeo/server/http_types.h"
#include "heatgeo/server/path_service.h"
#include "heatgeo/server/query_service.h"
#include "heatgeo/server/quota.h"
#include "heatgeo/server/responses.h"
#include "heatgeo/server/route_table.h"
#include "heatgeo/server/service_context.h"
#include "heatgeo/server/static_files.h"
#include "heatgeo/server/table_service.h"
#include "heatgeo/server/upload_service.h"

namespace heatgeo::server {

class Service {
 public:
  // Opens (creating) the data directory and loads the index of stored meshes;
  // loads the key file when one is configured (throws when it cannot). Files
  // are written through `ops` (tests make them fail).
  explicit Service(Config config, FileOps ops = FileOps::system());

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
  static HttpResponse errorResponse(const ApiError& e) { return server::errorResponse(e); }
  // Maps an exception (see toApiError), logging 5xx detail once with the request ID.
  HttpResponse exceptionResponse(std::exception_ptr ep, const HttpRequest& req) {
    return encoder_.exceptionResponse(ep, req);
  }
  // Adds X-Request-Id, CORS headers and gzip; records metrics; writes the
  // access log line. Call exactly once per response.
  void finish(const HttpRequest& req, HttpResponse& res, std::string_view route_template,
              Clock::time_point received) {
    encoder_.finish(req, res, route_template, received);
  }

  void setReady(bool ready) { admin_.setReady(ready); }
  void setDraining() { admin_.setDraining(); }
  const Config& config() const { return ctx_.config; }
  Metrics& metrics() { return ctx_.metrics; }
  Registry& registry() { return ctx_.registry; }

  // The endpoint groups, for tests without sockets.
  UploadService& uploads() { return uploads_; }
  QueryService& queries() { return queries_; }
  AdminService& admin() { return admin_; }
  const ThreadBudget& queryThreads() const { return ctx_.query_threads; }

  // Sets how uploads are placed behind a balancer (http_server.cpp makes the
  // balancer client for --balancer-url; tests inject a fake). Unset: uploads
  // are prepared where they arrive.
  void setPlacement(std::unique_ptr<Placement> placement) { ctx_.placement = std::move(placement); }

 private:
  HttpResponse route(HttpRequest& req, const RouteMatch& match, Clock::time_point received);
  // GET/HEAD of a path no route matches: a file of the web viewer, or 404.
  HttpResponse staticFile(const HttpRequest& req) const;
  // Who is calling, and whether they may call this route (401, 403, 429).
  // (Once authenticated before the body was read, only the role is checked.)
  Principal authorize(const HttpRequest& req, RouteId route, bool list_all);
  static Principal requireRole(const Principal& who, RouteId route, bool list_all);

  ServiceContext ctx_;
  ResponseEncoder encoder_;
  UploadService uploads_;
  QueryService queries_;
  PathService paths_;
  TableService tables_;
  AdminService admin_;
  std::unique_ptr<Authenticator> auth_;  // null: authentication off
  RateLimiter rate_;
  StaticFiles web_;
};

}  // namespace heatgeo::server
