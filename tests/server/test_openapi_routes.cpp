// The route table against proto/openapi.yaml: every route the server has is
// an operation of the document, and every operation of the document is a
// route (or the viewer's static files at "/"). A route added to the server
// without the document, or the other way round, fails here.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <set>
#include <string>
#include <utility>

#include "heatgeo/server/route_table.h"

namespace {

using Operation = std::pair<std::string, std::string>;  // method (upper case), path

// The operations under `paths:`: path keys indented two spaces, method keys four.
std::set<Operation> documentedOperations() {
  std::ifstream in(std::string(HEATGEO_SOURCE_DIR) + "/proto/openapi.yaml");
  EXPECT_TRUE(in) << "proto/openapi.yaml not readable";
  const std::regex path_key(R"(^  (/[^:]*):\s*$)");
  const std::regex method_key(R"(^    (get|put|post|delete|patch|head|options):)");
  std::set<Operation> out;
  bool in_paths = false;
  std::string path;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] != ' ' && line[0] != '#') in_paths = line.rfind("paths:", 0) == 0;
    if (!in_paths) continue;
    std::smatch m;
    if (std::regex_match(line, m, path_key)) {
      path = m[1];
    } else if (!path.empty() && std::regex_search(line, m, method_key)) {
      std::string method = m[1];
      for (char& c : method) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      out.emplace(method, path);
    }
  }
  return out;
}

TEST(OpenApiRoutes, EveryRouteIsDocumentedAndEveryOperationIsARoute) {
  const std::set<Operation> documented = documentedOperations();
  ASSERT_GE(documented.size(), 10u) << "the parser found too few operations";
  std::set<Operation> routes;
  for (const auto& r : heatgeo::server::routeTable()) {
    routes.emplace(std::string(r.method), std::string(r.path_template));
  }
  for (const auto& r : routes) {
    EXPECT_TRUE(documented.count(r)) << r.first << " " << r.second << " is a route but not in proto/openapi.yaml";
  }
  for (const auto& d : documented) {
    if (d == Operation{"GET", "/"}) continue;  // the viewer: static files, not a route
    EXPECT_TRUE(routes.count(d)) << d.first << " " << d.second << " is documented but not a route";
  }
}

}  // namespace
