// libFuzzer target: sniffing, then whichever reader the sniffer picks.
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return heatgeo_fuzz::fuzzOne(data, size, heatgeo::core::MeshFormat::kAuto);
}
