// POST /v1/meshes/{id}/distance: a typed DistanceRequest in, distances out.
// The query takes 1 to --query-threads units of the thread budget and runs
// the core with that many threads; batched queries run on the batch pool.
#pragma once

#include "heatgeo/server/auth.h"
#include "heatgeo/server/http_types.h"
#include "heatgeo/server/requests.h"
#include "heatgeo/server/service_context.h"

namespace heatgeo::server {

class QueryService {
 public:
  explicit QueryService(ServiceContext& ctx) : ctx_(ctx) {}

  // `who` is the authenticated client; its name is the namespace.
  HttpResponse handle(const DistanceRequest& req, Clock::time_point received,
                      const Principal& who = Principal::local());
  // The same on a mesh already resolved in `who`'s namespace (the router
  // resolves it before reading the body).
  HttpResponse handleOn(const MeshRef& ref, const DistanceRequest& req, Clock::time_point received,
                        const Principal& who);

 private:
  ServiceContext& ctx_;
};

}  // namespace heatgeo::server
