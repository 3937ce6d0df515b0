// `heatgeo nearest` and `heatgeo table`: closest surface points and distance
// tables on a mesh file, as the server's /nearest and /table compute them.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "heatgeo/heat_solver.h"

namespace heatgeo::cli {

struct NearestArgs {
  std::string mesh;
  std::string format;
  std::vector<std::string> points;  // "x,y,z"
  std::string points_file;          // lines of x y z (spaces or commas)
  std::string out;                  // empty: stdout
};

struct TableArgs {
  std::string mesh;
  std::string format;
  std::vector<std::string> sources;  // "V", "F:b0,b1,b2" or "x,y,z"
  std::vector<std::string> targets;  // empty: the sources
  std::string out;                   // empty: JSON on stdout; *.bin: float32 row-major
  std::size_t chunk = 64;            // rows solved together
  std::string method = "auto";       // auto | heat | exact (a run per row), as distance's
};

int runNearest(const NearestArgs& args);
int runTable(const TableArgs& args);

// "x,y,z" as a point; throws core::Error(kInvalidInput) naming the problem.
core::Vec3 parsePosition(const std::string& text);
// "V" (a vertex), "F:b0,b1,b2" (a surface point) or "x,y,z" (a position).
core::Source parseTableSource(const std::string& text);

// The two subcommands on `app`; run() is the exit status of the one given,
// or nullopt when neither was.
struct TableCommands {
  CLI::App* nearest = nullptr;
  CLI::App* table = nullptr;
  NearestArgs nearest_args;
  TableArgs table_args;
  std::optional<int> run() const;
};
void addTableCommands(CLI::App& app, TableCommands& commands);

}  // namespace heatgeo::cli
