#include "heatgeo/error.h"

namespace heatgeo::core {

std::string_view errorCodeName(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidInput:
      return "invalid_input";
    case ErrorCode::kInvalidMesh:
      return "invalid_mesh";
    case ErrorCode::kOutOfRange:
      return "out_of_range";
    case ErrorCode::kTooLarge:
      return "too_large";
    case ErrorCode::kUnsupportedFormat:
      return "unsupported_format";
    case ErrorCode::kSolverFailure:
      return "solver_failure";
    case ErrorCode::kIo:
      return "io_error";
    case ErrorCode::kInternal:
      return "internal";
  }
  return "internal";
}

}  // namespace heatgeo::core
