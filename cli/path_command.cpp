// `heatgeo path MESH --source S --target T [--target T ...]`: the geodesic
// paths of heatgeo/geodesic_path.h, written as the server's path response
// (proto/schemas/path_response.json) without its id, cache and timing.
#include <charconv>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "heatgeo/error.h"
#include "heatgeo/geodesic_path.h"

namespace heatgeo::cli {
namespace {

core::Source parseEnd(const std::string& text) {
  if (text.find(':') != std::string::npos) return parsePointSource(text);
  std::uint32_t v = 0;
  const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || p != text.data() + text.size() || text.empty()) {
    throw core::Error(core::ErrorCode::kInvalidInput,
                      "'" + text + "' is neither a vertex index nor F:b0,b1,b2");
  }
  return core::Source::atVertex(v);
}

}  // namespace

int runPath(const PathArgs& args) {
  const core::Source source = parseEnd(args.source);
  std::vector<core::Source> targets;
  for (const std::string& t : args.targets) targets.push_back(parseEnd(t));
  core::MeshFormat fmt = core::MeshFormat::kAuto;
  if (!args.format.empty()) {
    const auto parsed = core::formatFromName(args.format);
    if (!parsed) {
      throw core::Error(core::ErrorCode::kUnsupportedFormat,
                        "unknown format '" + args.format + "'");
    }
    fmt = *parsed;
  }
  const core::ReadResult read = core::readMeshFile(args.mesh, fmt);
  const auto solver = core::HeatSolver::prepare(read.mesh);
  const auto paths = core::geodesicPaths(*solver, source, targets);
  nlohmann::ordered_json j;
  j["count"] = paths.size();
  j["paths"] = nlohmann::ordered_json::array();
  for (const auto& p : paths) {
    if (!p) {
      j["paths"].push_back(nullptr);
      continue;
    }
    nlohmann::ordered_json one;
    one["length"] = p->length;
    one["points"] = nlohmann::ordered_json::array();
    for (const core::PathPoint& q : p->points) {
      one["points"].push_back({{"face", q.point.face}, {"bary", q.point.bary}, {"xyz", q.xyz}});
    }
    j["paths"].push_back(std::move(one));
  }
  const std::string text = j.dump() + "\n";
  if (args.out.empty()) {
    std::cout << text;
    return 0;
  }
  std::ofstream out(args.out);
  out << text;
  if (!out) throw core::Error(core::ErrorCode::kIo, "cannot write " + args.out);
  return 0;
}

}  // namespace heatgeo::cli
