// POST /v1/meshes/{id}/path: a typed PathRequest in, geodesic paths out
// (core/include/heatgeo/geodesic_path.h). One distance query from the
// source serves every target; the query and the traces take 1 to
// --query-threads units of the thread budget, as a distance query does.
#pragma once

#include "heatgeo/server/auth.h"
#include "heatgeo/server/http_types.h"
#include "heatgeo/server/requests.h"
#include "heatgeo/server/service_context.h"

namespace heatgeo::server {

class PathService {
 public:
  explicit PathService(ServiceContext& ctx) : ctx_(ctx) {}

  // On a mesh already resolved in `who`'s namespace. A target no path
  // reaches (another component) gets null.
  HttpResponse handleOn(const MeshRef& ref, const PathRequest& req, Clock::time_point received,
                        const Principal& who);

 private:
  ServiceContext& ctx_;
};

}  // namespace heatgeo::server
