// POST /v1/meshes/{id}/nearest and /v1/meshes/{id}/table (docs/nearest.md).
//
// nearest: the closest surface point of each point in space, from the
// solver's SurfaceLocator. table: row i the distances from source i alone
// to every target, solved through distanceBatch a chunk of rows at a time
// (--table-chunk) and streamed as it is computed, so the memory a table
// takes is one chunk's fields, whatever its size. Each chunk runs on the
// batch pool with units of the thread budget, like a batched query, and
// the request counts against the client's queries in progress until its
// last row is sent. With "method": "exact" each row is an exact run
// (exact_query.h): one thread, within --exact-max-vertices, and the whole
// table within --exact-timeout-ms, solved before the status is sent so
// that a timeout is a 504 rather than a truncated body.
#pragma once

#include <string>
#include <vector>

#include "heatgeo/heat_solver.h"
#include "heatgeo/server/auth.h"
#include "heatgeo/server/config.h"
#include "heatgeo/server/http_types.h"
#include "heatgeo/server/requests.h"
#include "heatgeo/server/service_context.h"

namespace heatgeo::server {

struct NearestRequest {
  std::vector<core::Vec3> points;
};

struct TableRequest {
  std::vector<core::Source> sources;              // the rows
  std::vector<core::Source> targets;              // the columns (the sources when not given)
  bool binary = false;                            // Accept: application/octet-stream
  DistanceMethod method = DistanceMethod::kAuto;  // "method": "auto" | "heat" | "exact"
};

// {"points": [[x, y, z], ...]}: at most --max-nearest-points (413), each
// three finite numbers (400). Throws ApiError.
NearestRequest parseNearestRequest(const HttpRequest& req, const Limits& limits);
// {"sources": [...], "targets": [...], "method": ...}: sources, targets and method as /distance
// takes them, nonempty, within --max-table-rows, --max-table-cols and
// --max-table-cells (413). Throws ApiError.
TableRequest parseTableRequest(const HttpRequest& req, const Limits& limits);

class TableService {
 public:
  explicit TableService(ServiceContext& ctx) : ctx_(ctx) {}

  HttpResponse nearest(const MeshRef& ref, const NearestRequest& req, Clock::time_point received,
                       const Principal& who);
  HttpResponse table(const MeshRef& ref, const TableRequest& req, Clock::time_point received,
                     const Principal& who);

 private:
  ServiceContext& ctx_;
};

}  // namespace heatgeo::server
