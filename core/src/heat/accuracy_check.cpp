// PrepareOptions::check_accuracy (heat_solver.h): the prepared heat method
// against exact geodesics from a few spread vertices.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <vector>

#include "heatgeo/exact_geodesics.h"
#include "heatgeo/heat_solver.h"
#include "solver_impl.h"
#include "tuning.h"

namespace heatgeo::core::heat {

AccuracyCheck checkAccuracy(const HeatSolver& solver, const TinyComponents* tiny) {
  const auto start = std::chrono::steady_clock::now();
  AccuracyCheck check;
  const std::size_t n = solver.numVertices();
  // The sources are spread over the vertices the heat method answers: a
  // source on a tiny component gets exact distances, and would hide the
  // heat method's error elsewhere.
  std::vector<std::uint32_t> heat_vertices;
  for (std::uint32_t v = 0; v < n; ++v) {
    if (tiny == nullptr || !tiny->contains(v)) heat_vertices.push_back(v);
  }
  const std::size_t sources = heat_vertices.empty() ? 0 : tuning::kAccuracyCheckSources;
  const ExactGeodesics exact(solver.mesh());
  constexpr double kGolden = 0.6180339887498949;  // 1/φ: a low-discrepancy spread
  double mean_sum = 0, largest = 0, worst = 0;
  for (std::size_t k = 0; k < sources; ++k) {
    const double at = std::fmod(0.25 + kGolden * static_cast<double>(k), 1.0);
    const std::uint32_t v = heat_vertices[static_cast<std::size_t>(
        at * static_cast<double>(heat_vertices.size() - 1))];
    const Source source[] = {Source::atVertex(v)};
    const std::vector<double> truth = exact.distance(source);
    const std::vector<double> heat = solver.distance(source);
    double relative = 0;
    std::size_t counted = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (std::isfinite(truth[i]) != std::isfinite(heat[i])) check.within_bounds = false;
      if (!std::isfinite(truth[i]) || !std::isfinite(heat[i])) continue;
      largest = std::max(largest, truth[i]);
      worst = std::max(worst, std::abs(heat[i] - truth[i]));
      if (truth[i] > 0) {
        relative += std::abs(heat[i] - truth[i]) / truth[i];
        ++counted;
      }
    }
    mean_sum += counted ? relative / static_cast<double>(counted) : 0.0;
    ++check.sources;
  }
  check.checked = true;
  check.mean_relative_error = sources ? mean_sum / static_cast<double>(check.sources) : 0.0;
  check.max_error = largest > 0 ? worst / largest : 0.0;
  check.within_bounds = check.within_bounds &&
                        check.mean_relative_error <= tuning::kAccuracyCheckMeanBound &&
                        check.max_error <= tuning::kAccuracyCheckMaxBound;
  check.ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return check;
}

}  // namespace heatgeo::core::heat
