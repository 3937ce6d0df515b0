// The `heatgeo` command line: each subcommand is a function from parsed
// options to an exit status, so main() only wires CLI11 to them.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"

namespace heatgeo::cli {

struct InfoArgs {
  std::string mesh;
  std::string format;  // empty: from the extension, then by sniffing
};

struct DistanceArgs {
  std::string mesh;
  std::string format;
  std::vector<std::uint32_t> vertex_sources;
  std::vector<std::string> point_sources;  // "F:b0,b1,b2"
  double time_factor = 1.0;
  std::string boundary = "average";
  std::string laplacian = "auto";
  // auto | heat | exact (heatgeo/exact_geodesics.h); auto: exact where the
  // prepare's accuracy check finds the heat method outside its bounds, as
  // the server's default does.
  std::string method = "auto";
  std::string out;  // empty: stdout; *.bin: float64 little-endian
};

struct GenerateArgs {
  std::string kind;  // icosphere, torus, grid, cylinder, disk
  int level = 4;     // icosphere level or grid/ring resolution
  std::string out;
};

struct KeygenArgs {
  std::string name;           // the client (namespace) the key belongs to
  std::string role = "read";  // read | write | admin
};

// `heatgeo path`: geodesic paths (heatgeo/geodesic_path.h) as JSON.
struct PathArgs {
  std::string mesh;
  std::string format;
  std::string source;                // a vertex index or F:b0,b1,b2
  std::vector<std::string> targets;  // each a vertex index or F:b0,b1,b2
  std::string out;                   // empty: stdout
};

int runInfo(const InfoArgs& args);
int runPath(const PathArgs& args);
int runKeygen(const KeygenArgs& args);
int runDistance(const DistanceArgs& args);
int runGenerate(const GenerateArgs& args);

// Parses "F:b0,b1,b2"; throws core::Error(kInvalidInput) naming the problem.
core::Source parsePointSource(const std::string& text);
core::BoundaryCondition parseBoundary(const std::string& name);

}  // namespace heatgeo::cli
