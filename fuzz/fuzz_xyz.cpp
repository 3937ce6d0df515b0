// libFuzzer target: the xyz / pts point-cloud reader, point clouds allowed
// (see fuzz_common.h for what is checked).
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return heatgeo_fuzz::fuzzOne(data, size, heatgeo::core::MeshFormat::kXyz, true);
}
