// /nearest and /table: see table_service.h.
#include "heatgeo/server/table_service.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "heatgeo/error.h"
#include "heatgeo/server/api_error.h"
#include "heatgeo/server/codec.h"
#include "heatgeo/server/domain_error.h"
#include "heatgeo/server/exact_query.h"
#include "heatgeo/server/json_out.h"
#include "heatgeo/server/quota.h"
#include "heatgeo/server/requests.h"
#include "heatgeo/server/responses.h"

namespace heatgeo::server {

namespace {

using nlohmann::json;

ApiError tooLarge(const std::string& message) {
  return ApiError(413, core::errorCodeName(core::ErrorCode::kTooLarge), message);
}

// checkSources with errors naming the list.
void checkList(const core::HeatSolver& solver, std::span<const core::Source> list,
               const std::string& name) {
  try {
    solver.checkSources(list);
  } catch (const core::Error& e) {
    throw core::Error(e.code(), name + ": " + e.what());
  }
}

// A table in progress: the rows left, solved a chunk at a time.
class TableJob {
 public:
  TableJob(ServiceContext& ctx, AdmittedQuery admitted, std::vector<core::Source> rows,
           std::vector<core::Source> cols, std::string client, bool binary, std::size_t chunk)
      : ctx_(ctx),
        admitted_(std::move(admitted)),
        rows_(std::move(rows)),
        cols_(std::move(cols)),
        client_(std::move(client)),
        binary_(binary),
        chunk_(chunk) {}

  // Rows as exact runs (nullptr: the heat method), and the response's
  // "method" member.
  void setMethod(std::shared_ptr<const ExactRuns> exact, std::string method_json) {
    exact_ = std::move(exact);
    method_json_ = std::move(method_json);
  }

  bool done() const { return next_ >= rows_.size(); }

  // The next chunk's rows, encoded (the JSON opening before the first, its
  // closing after the last).
  std::string nextPiece(Clock::time_point deadline) {
    const std::size_t begin = next_, end = std::min(rows_.size(), next_ + chunk_);
    std::vector<std::vector<core::Source>> sets;
    sets.reserve(end - begin);
    for (std::size_t i = begin; i < end; ++i) sets.push_back({rows_[i]});
    std::vector<double> values;  // row-major, (end - begin) × cols
    const core::HeatSolver& solver = *admitted_.lookup.solver;
    ctx_.batch_pool.run(
        client_,
        [&] {
          // An exact run is single-threaded: it takes one unit.
          const std::size_t units =
              ctx_.query_threads.acquire(client_, exact_ ? 1 : ctx_.config.query_threads, deadline);
          if (units == 0) throw DomainError(Fault::kBusy, "too many queries in progress");
          ThreadBudget::Lease lease(ctx_.query_threads, units);
          if (exact_) {
            // Exact rows: one run a source, read at the targets as evaluate does.
            values.reserve(sets.size() * cols_.size());
            for (const auto& set : sets) {
              const std::vector<double> field = exact_->field(set);
              for (const core::Source& t : cols_) {
                values.push_back(t.kind == core::Source::Kind::kVertex
                                     ? field[t.vertex]
                                     : solver.evaluate(field, t.point));
              }
            }
          } else {
            values = solver.distanceTable(sets, cols_, {.threads = static_cast<unsigned>(units)});
          }
        },
        deadline);
    std::string out;
    if (!binary_) {
      out.reserve(sets.size() * (cols_.size() * 20 + 4) + 64);
      if (begin == 0) {
        out += "{\"rows\":" + std::to_string(rows_.size()) +
               ",\"cols\":" + std::to_string(cols_.size()) + ",\"method\":" + method_json_ +
               ",\"distances\":[";
      }
    }
    for (std::size_t r = 0; r < sets.size(); ++r) {
      const std::span<const double> row(values.data() + r * cols_.size(), cols_.size());
      if (binary_) {
        appendFloat32Le(out, row);
      } else {
        if (begin + r > 0) out += ',';
        appendNumberArray(out, row);
      }
    }
    next_ = end;
    if (!binary_ && done()) out += "]}\n";
    return out;
  }

 private:
  ServiceContext& ctx_;
  AdmittedQuery admitted_;
  std::vector<core::Source> rows_;
  std::vector<core::Source> cols_;  // resolved: no positions
  std::string client_;
  bool binary_;
  std::size_t chunk_;
  std::size_t next_ = 0;
  std::shared_ptr<const ExactRuns> exact_;
  std::string method_json_;
};

}  // namespace

NearestRequest parseNearestRequest(const HttpRequest& req, const Limits& limits) {
  const json body = parseJsonBody(req, {"points"});
  if (!body.contains("points")) throw badRequest("\"points\" is required");
  const json& points = body["points"];
  if (!points.is_array() || points.empty()) {
    throw badRequest("points: expected a nonempty array of [x, y, z]");
  }
  if (points.size() > limits.max_nearest_points) {
    throw tooLarge("points: " + std::to_string(points.size()) + " points, more than the limit of " +
                   std::to_string(limits.max_nearest_points) + " (--max-nearest-points)");
  }
  NearestRequest out;
  out.points.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    out.points.push_back(parsePoint(points[i], "points[" + std::to_string(i) + "]"));
  }
  return out;
}

TableRequest parseTableRequest(const HttpRequest& req, const Limits& limits) {
  const json body = parseJsonBody(req, {"sources", "targets", "method"});
  if (!body.contains("sources")) throw badRequest("\"sources\" is required");
  TableRequest out;
  out.binary = wantsBinary(req);
  if (body.contains("method")) out.method = parseMethod(body["method"]);
  out.sources =
      parseSourceList(body["sources"], "sources", limits.max_table_rows, "--max-table-rows");
  if (body.contains("targets")) {
    out.targets =
        parseSourceList(body["targets"], "targets", limits.max_table_cols, "--max-table-cols");
  } else if (out.sources.size() > limits.max_table_cols) {
    throw tooLarge("targets (the sources): " + std::to_string(out.sources.size()) +
                   " entries, more than the limit of " + std::to_string(limits.max_table_cols) +
                   " (--max-table-cols)");
  } else {
    out.targets = out.sources;
  }
  const std::size_t cells = out.sources.size() * out.targets.size();
  if (cells > limits.max_table_cells) {
    throw tooLarge("the table has " + std::to_string(out.sources.size()) + " x " +
                   std::to_string(out.targets.size()) + " = " + std::to_string(cells) +
                   " cells, more than the limit of " + std::to_string(limits.max_table_cells) +
                   " (--max-table-cells)");
  }
  return out;
}

HttpResponse TableService::nearest(const MeshRef& ref, const NearestRequest& req,
                                   Clock::time_point received, const Principal& who) {
  const auto deadline = ctx_.deadlineFrom(received);
  const AdmittedQuery admitted = ctx_.admitQuery(ref, who, deadline);
  const core::HeatSolver& solver = *admitted.lookup.solver;
  const std::size_t units =
      ctx_.query_threads.acquire(who.name, ctx_.config.query_threads, deadline);
  if (units == 0) throw DomainError(Fault::kBusy, "too many queries in progress");
  std::vector<core::ClosestPoint> found;
  {
    ThreadBudget::Lease lease(ctx_.query_threads, units);
    found = solver.nearest(req.points, static_cast<unsigned>(units));
  }
  HttpResponse res;
  std::string& out = res.body;
  out.reserve(64 + found.size() * 160);
  out += "{\"id\":";
  appendString(out, ref.id);
  out += ",\"points\":[";
  for (std::size_t i = 0; i < found.size(); ++i) {
    const core::ClosestPoint& c = found[i];
    out += i == 0 ? "{" : ",{";
    if (c.vertex) {  // a point cloud: its nearest point, no face to stand on
      out += "\"vertex\":";
      out += std::to_string(*c.vertex);
      out += ",\"xyz\":";
      appendNumberArray(out, c.xyz);
    } else {
      appendSurfacePoint(out, c.point.face, c.point.bary, c.xyz);
    }
    out += ",\"distance\":";
    appendNumber(out, c.distance);
    out += '}';
  }
  out += "]}\n";
  return res;
}

HttpResponse TableService::table(const MeshRef& ref, const TableRequest& req,
                                 Clock::time_point received, const Principal& who) {
  const auto deadline = ctx_.deadlineFrom(received);
  AdmittedQuery admitted = ctx_.admitQuery(ref, who, deadline);
  const core::HeatSolver& solver = *admitted.lookup.solver;
  checkList(solver, req.sources, "sources");
  checkList(solver, req.targets, "targets");
  const bool exact = resolveExact(req.method, solver, ctx_.config.limits);
  std::vector<core::Source> rows = solver.resolve(req.sources);
  std::vector<core::Source> cols = solver.resolve(req.targets);
  const std::size_t chunk = std::max<std::size_t>(ctx_.config.limits.table_chunk, 1);
  const std::size_t num_rows = rows.size(), num_cols = cols.size();
  auto job = std::make_shared<TableJob>(ctx_, std::move(admitted), std::move(rows), std::move(cols),
                                        who.name, req.binary, chunk);
  MethodInfo method;
  method.exact = exact;
  method.automatic = req.method == DistanceMethod::kAuto;
  if (!exact) {
    method.laplacian = std::string(laplacianName(solver.stats().laplacian));
    method.time_step = solver.stats().time_step;
  }
  job->setMethod(
      exact ? std::make_shared<const ExactRuns>(solver, ctx_.config.limits.exact_timeout_ms)
            : nullptr,
      methodJson(method).dump());
  // The first chunk before the status is sent: a busy server or a failed
  // solve is still an error response. Later failures end the stream early.
  auto first = std::make_shared<std::string>(job->nextPiece(deadline));
  HttpResponse res;
  res.content_type = req.binary ? "application/octet-stream" : "application/json";
  res.setHeader("X-Heatgeo-Rows", std::to_string(num_rows));
  res.setHeader("X-Heatgeo-Cols", std::to_string(num_cols));
  res.setHeader("X-Heatgeo-Method", methodHeader(method));
  if (exact) {
    // Exact rows are slow and bounded by one timeout: all of them before
    // the status, so that running out of time is a 504, not a cut body.
    while (!job->done()) *first += job->nextPiece(deadline);
    res.body = std::move(*first);
    return res;
  }
  const double timeout_s = ctx_.config.limits.request_timeout_s;
  res.stream = [job, first, timeout_s](const HttpResponse::Sink& sink) {
    if (!sink(*first)) return false;
    first->clear();
    first->shrink_to_fit();
    while (!job->done()) {
      const auto chunk_deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                     std::chrono::duration<double>(timeout_s));
      try {
        if (!sink(job->nextPiece(chunk_deadline))) return false;
      } catch (const std::exception& e) {
        // The status is sent: the client sees a truncated body.
        spdlog::warn("table stream ended early: {}", e.what());
        return false;
      }
    }
    return true;
  };
  return res;
}

}  // namespace heatgeo::server
