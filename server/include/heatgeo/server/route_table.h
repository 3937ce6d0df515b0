// The one table of routes: a method and a path template per endpoint, and
// the matcher that maps a request's path onto it. Nothing else: what a
// route does is the handler's (service.cpp dispatches on RouteId).
#pragma once

#include <map>
#include <string>
#include <string_view>
#include <vector>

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
  kPath,
  kNearest,
  kTable,
};

struct RouteSpec {
  RouteId id;
  std::string_view method;
  std::string_view path_template;  // the metrics label, e.g. "/v1/meshes/{id}"
};

const std::vector<RouteSpec>& routeTable();

struct RouteMatch {
  const RouteSpec* route = nullptr;  // null: no route for this method
  std::string path_template;         // "unmatched" when the path matches nothing
  std::vector<std::string> allowed;  // methods this path accepts (for 405 and CORS)
  std::map<std::string, std::string> params;
};
// HEAD matches the GET route of the same path.
RouteMatch matchRoute(std::string_view method, std::string_view path);

}  // namespace heatgeo::server
