// PrepareOptions::progress: the phases in order on the preparing thread, a
// nondecreasing share ending at 1, and results that do not depend on it.
#include <gtest/gtest.h>

#include <memory>
#include <thread>
#include <utility>
#include <vector>

#include "heatgeo/generators.h"
#include "heatgeo/heat_solver.h"

namespace heatgeo::core {
namespace {

struct Call {
  PreparePhase phase;
  double fraction;
  std::thread::id thread;
};

std::vector<Call> prepareRecording(const Mesh& mesh, PrepareOptions options,
                                   std::shared_ptr<const HeatSolver>* solver = nullptr) {
  std::vector<Call> calls;
  options.progress = [&](PreparePhase phase, double fraction) {
    calls.push_back({phase, fraction, std::this_thread::get_id()});
  };
  auto prepared = HeatSolver::prepare(mesh, options);
  if (solver != nullptr) *solver = std::move(prepared);
  return calls;
}

void expectOrdered(const std::vector<Call>& calls, bool intrinsic) {
  ASSERT_FALSE(calls.empty());
  EXPECT_EQ(calls.front().phase, PreparePhase::kOperators);
  EXPECT_EQ(calls.back().phase, PreparePhase::kDone);
  EXPECT_EQ(calls.back().fraction, 1.0);
  bool saw_intrinsic = false, saw_factor = false;
  for (std::size_t i = 0; i < calls.size(); ++i) {
    EXPECT_EQ(calls[i].thread, std::this_thread::get_id()) << "call " << i;
    EXPECT_GE(calls[i].fraction, 0.0);
    EXPECT_LE(calls[i].fraction, 1.0);
    if (i > 0) {
      EXPECT_GE(static_cast<int>(calls[i].phase), static_cast<int>(calls[i - 1].phase));
      EXPECT_GE(calls[i].fraction, calls[i - 1].fraction) << "call " << i;
    }
    saw_intrinsic = saw_intrinsic || calls[i].phase == PreparePhase::kIntrinsic;
    saw_factor = saw_factor || calls[i].phase == PreparePhase::kFactor;
  }
  EXPECT_EQ(saw_intrinsic, intrinsic);
  EXPECT_TRUE(saw_factor);
}

TEST(PrepareProgress, PhasesInOrderOnTheCallingThread) {
  const Mesh mesh = torus(60, 30);  // 1,800 vertices: the default refines it
  for (unsigned threads : {1u, 2u}) {
    PrepareOptions options;
    options.threads = threads;
    options.laplacian = LaplacianKind::kIntrinsicDelaunay;
    expectOrdered(prepareRecording(mesh, options), /*intrinsic=*/true);
    options.laplacian = LaplacianKind::kCotan;
    expectOrdered(prepareRecording(mesh, options), /*intrinsic=*/false);
  }
  // The default's refinement, its factorizations side by side.
  PrepareOptions options;
  options.threads = 2;
  std::shared_ptr<const HeatSolver> solver;
  expectOrdered(prepareRecording(mesh, options, &solver), /*intrinsic=*/true);
  EXPECT_EQ(solver->stats().laplacian, LaplacianKind::kIntrinsicDelaunayRefined);
}

TEST(PrepareProgress, ResultsDoNotDependOnIt) {
  const Mesh mesh = icosphere(4);
  for (unsigned threads : {1u, 2u}) {
    PrepareOptions options;
    options.threads = threads;
    const auto plain = HeatSolver::prepare(mesh, options);
    std::shared_ptr<const HeatSolver> reported;
    prepareRecording(mesh, options, &reported);
    const std::vector<Source> sources{Source::atVertex(7)};
    EXPECT_EQ(plain->distance(sources), reported->distance(sources));
  }
}

TEST(PrepareProgress, AThrowingCallbackDoesNotAbortThePreparation) {
  const Mesh mesh = icosphere(3);
  PrepareOptions options;
  options.progress = [](PreparePhase, double) { throw std::runtime_error("display gone"); };
  const auto solver = HeatSolver::prepare(mesh, options);
  const std::vector<Source> sources{Source::atVertex(0)};
  EXPECT_EQ(solver->distance(sources)[0], 0.0);
}

}  // namespace
}  // namespace heatgeo::core
