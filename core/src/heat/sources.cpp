// Source checks, evaluation at surface points, and the solver's accessors.
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "heat/solver_impl.h"
#include "heatgeo/error.h"
#include "parallel.h"
#include "tuning.h"

namespace heatgeo::core {

void HeatSolver::checkSources(std::span<const Source> sources) const {
  if (sources.empty()) throw Error(ErrorCode::kInvalidInput, "source set is empty");
  for (std::size_t s = 0; s < sources.size(); ++s) {
    const Source& src = sources[s];
    if (src.kind == Source::Kind::kPosition) {
      for (double x : src.position) {
        if (!std::isfinite(x) || std::abs(x) > SurfaceLocator::kMaxCoordinate) {
          throw Error(ErrorCode::kInvalidInput,
                      "source " + std::to_string(s) +
                          ": point coordinates must be finite numbers of magnitude at most 1e30");
        }
      }
      continue;
    }
    if (src.kind == Source::Kind::kVertex) {
      if (src.vertex >= impl_->num_vertices) {
        throw Error(ErrorCode::kOutOfRange, "source " + std::to_string(s) + ": vertex " +
                                                std::to_string(src.vertex) + " is out of range (" +
                                                std::to_string(impl_->num_vertices) + " vertices)");
      }
      continue;
    }
    if (src.point.face >= impl_->input.faces.size()) {
      throw Error(ErrorCode::kOutOfRange,
                  "source " + std::to_string(s) + ": face " + std::to_string(src.point.face) +
                      " is out of range (" + std::to_string(impl_->input.faces.size()) + " faces)");
    }
    double sum = 0;
    for (double b : src.point.bary) {
      if (!std::isfinite(b) || b < 0) {
        throw Error(
            ErrorCode::kInvalidInput,
            "source " + std::to_string(s) + ": barycentric weights must be finite and nonnegative");
      }
      sum += b;
    }
    if (!(sum > 0)) {
      throw Error(ErrorCode::kInvalidInput,
                  "source " + std::to_string(s) + ": barycentric weights sum to zero");
    }
  }
}

std::vector<Source> HeatSolver::resolve(std::span<const Source> sources) const {
  checkSources(sources);
  std::vector<Source> out(sources.begin(), sources.end());
  for (Source& src : out) {
    if (src.kind != Source::Kind::kPosition) continue;
    if (impl_->cloud_index) {
      src = Source::atVertex(impl_->cloud_index->nearest(src.position));
      continue;
    }
    const ClosestPoint c = impl_->locator->closest(src.position);
    src = Source::atPoint(c.point.face, c.point.bary);
  }
  return out;
}

std::vector<ClosestPoint> HeatSolver::nearest(std::span<const Vec3> points,
                                              unsigned threads) const {
  const unsigned budget = threads != 0 ? threads : impl_->default_threads;
  if (impl_->locator) return impl_->locator->closest(points, budget);
  // A point cloud: the nearest cloud point, under the locator's input rules.
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (double x : points[i]) {
      if (!std::isfinite(x) || std::abs(x) > SurfaceLocator::kMaxCoordinate) {
        throw Error(ErrorCode::kInvalidInput,
                    "point " + std::to_string(i) +
                        ": coordinates must be finite numbers of magnitude at most 1e30");
      }
    }
  }
  std::vector<ClosestPoint> out(points.size());
  const std::size_t parts = std::clamp<std::size_t>(
      (points.size() + tuning::kLocatorPartMin - 1) / tuning::kLocatorPartMin, 1, budget);
  detail::runParts(parts, [&](std::size_t p, std::size_t count) {
    const auto [begin, end] = detail::partOf(points.size(), p, count);
    for (std::size_t i = begin; i < end; ++i) {
      const detail::PointIndex::Hit hit = impl_->cloud_index->nearestHit(points[i]);
      ClosestPoint& c = out[i];
      c.vertex = hit.index;
      c.xyz = impl_->input.vertices[hit.index];
      c.distance = std::sqrt(hit.squared_distance);
    }
  });
  return out;
}

double HeatSolver::evaluate(std::span<const double> field, const SurfacePoint& point) const {
  if (field.size() != impl_->num_vertices) {
    throw Error(ErrorCode::kInvalidInput, "field has the wrong length");
  }
  checkSources(std::span<const Source>{std::array{Source{Source::Kind::kPoint, 0, point, {}}}});
  const Triangle& f = impl_->input.faces[point.face];
  const auto& b = point.bary;
  const double sum = b[0] + b[1] + b[2];
  double value = 0;
  for (int i = 0; i < 3; ++i) {
    if (b[i] == 0) continue;
    if (std::isinf(field[f[i]])) return heat::kInf;
    value += b[i] * field[f[i]];
  }
  return value / sum;
}

std::size_t HeatSolver::numVertices() const {
  return impl_->num_vertices;
}
std::size_t HeatSolver::numFaces() const {
  return impl_->input.faces.size();
}

const Mesh& HeatSolver::mesh() const { return impl_->input; }
std::size_t HeatSolver::bytesHeld() const {
  return impl_->bytes + impl_->path_tracer_bytes.load(std::memory_order_acquire);
}
const PrepareStats& HeatSolver::stats() const {
  return impl_->stats;
}

std::size_t workPoolIdleBytes() {
  return detail::WorkPool::instance().idleBytes();
}

}  // namespace heatgeo::core
