// Response encoding: JSON and error bodies, and what every response gets on
// its way out (request ID, replica name, CORS, gzip, metrics, access log).
// No routing and no handler logic here.
#pragma once

#include <exception>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "heatgeo/server/api_error.h"
#include "heatgeo/server/config.h"
#include "heatgeo/server/http_types.h"
#include "heatgeo/server/mesh_id.h"
#include "heatgeo/server/metrics.h"
#include "heatgeo/server/route_table.h"
#include "heatgeo/server/solver_cache.h"

namespace heatgeo::server {

// `body` serialized (invalid UTF-8 replaced), with a final newline.
HttpResponse jsonResponse(int status, const nlohmann::json& body);
// An error response with the standard body, Retry-After and extra headers.
HttpResponse errorResponse(const ApiError& e);
// {"time_factor", "boundary", "laplacian"}, as uploads and listings show them.
nlohmann::json optionsJson(const MeshOptions& o);
// A 204 without a body.
HttpResponse noContent();

// Which method produced a query's distances, as responses report it:
// {"name": "heat", "laplacian": ..., "time_step": t} or {"name": "exact"},
// with "chosen_by": "auto" (the default method) or "request".
struct MethodInfo {
  bool exact = false;
  bool automatic = false;  // chosen by method "auto" (the default)
  std::string laplacian;  // heat only: the Laplacian used (kAuto resolved)
  double time_step = 0;   // heat only: t
};
// The JSON object, and the X-Heatgeo-Method header's value
// ("heat; laplacian=intrinsic_delaunay; time_step=0.0012" or "exact").
nlohmann::json methodJson(const MethodInfo& m);
std::string methodHeader(const MethodInfo& m);

// The distances of one query, and where its time went, for encoding.
struct DistanceFields {
  MethodInfo method;
  std::string id;  // the API ID
  std::size_t vertices = 0;
  std::vector<std::vector<double>> fields;  // one per source set (at the targets, if given)
  bool batched = false;                     // "fields": [...] rather than one "distances"
  bool cache_hit = false;
  double prepare_ms = 0;
  double queue_ms = 0;
  double solve_ms = 0;
  double total_ms = 0;
};
// application/json: {"id", "vertices", "count", "distances" | "fields", "cache", "timing"}.
HttpResponse jsonDistanceResponse(const DistanceFields& d);
// application/octet-stream: float32 little-endian fields, sizes in X-Heatgeo-* headers.
HttpResponse binaryDistanceResponse(const DistanceFields& d);

// The client's X-Request-Id when it matches [A-Za-z0-9-]{1,64}, else a fresh one.
std::string requestIdFor(const std::optional<std::string>& client_value);

// At most 256 bytes of `s`, control characters and quotes replaced: safe in a log line.
std::string sanitizeForLog(std::string_view s);

class ResponseEncoder {
 public:
  ResponseEncoder(const Config& config, Metrics& metrics) : config_(config), metrics_(metrics) {}

  // Maps an exception (toApiError), logging 5xx detail once with the request ID.
  HttpResponse exceptionResponse(std::exception_ptr ep, const HttpRequest& req);

  // OPTIONS on a known path: Allow, and the CORS preflight answer.
  HttpResponse preflight(const HttpRequest& req, const RouteMatch& match) const;

  // Adds X-Request-Id, CORS headers and gzip; records metrics; writes the
  // access log line. Call exactly once per response.
  void finish(const HttpRequest& req, HttpResponse& res, std::string_view route_template,
              Clock::time_point received);

 private:
  bool originAllowed(const std::string& origin) const;

  const Config& config_;
  Metrics& metrics_;
};

}  // namespace heatgeo::server
