// Inputs found by the fuzz targets (fuzz/): each once crashed a reader or
// broke an invariant; now each must fail cleanly with the right code, or read.
#include <gtest/gtest.h>

#include "heatgeo/io.h"
#include "io_test_support.h"

namespace heatgeo::core {
namespace {

using testing::expectReadError;

TEST(FuzzRegressions, Placeholder) {
  // Keeps the suite non-empty until the first finding lands.
  expectReadError("ply\n", MeshFormat::kPly, ErrorCode::kInvalidInput, "no end_header");
}

}  // namespace
}  // namespace heatgeo::core
