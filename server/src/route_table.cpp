#include "heatgeo/server/route_table.h"

#include <algorithm>
#include <regex>

namespace heatgeo::server {

namespace {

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
      {RouteId::kPath, "POST", "/v1/meshes/{id}/path"},
      {RouteId::kNearest, "POST", "/v1/meshes/{id}/nearest"},
      {RouteId::kTable, "POST", "/v1/meshes/{id}/table"},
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

}  // namespace heatgeo::server
