#include "commands.h"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "heatgeo/error.h"
#include "heatgeo/exact_geodesics.h"
#include "heatgeo/generators.h"
#include "heatgeo/report.h"
#include "progress.h"

namespace heatgeo::cli {
namespace {

using core::Error;
using core::ErrorCode;

core::ReadResult load(const std::string& path, const std::string& format) {
  core::MeshFormat fmt = core::MeshFormat::kAuto;
  if (!format.empty()) {
    const auto parsed = core::formatFromName(format);
    if (!parsed) throw Error(ErrorCode::kUnsupportedFormat, "unknown format '" + format + "'");
    fmt = *parsed;
  }
  core::ReadLimits limits;
  limits.point_clouds = true;  // a file without faces is a point cloud
  return core::readMeshFile(path, fmt, limits);
}

double parseDouble(std::string_view s, const std::string& what) {
  double value = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || ptr != s.data() + s.size()) {
    throw Error(ErrorCode::kInvalidInput, "bad number '" + std::string(s) + "' in " + what);
  }
  return value;
}

}  // namespace

core::Source parsePointSource(const std::string& text) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) {
    throw Error(ErrorCode::kInvalidInput, "point source '" + text + "' is not F:b0,b1,b2");
  }
  std::uint32_t face = 0;
  const auto [p, ec] = std::from_chars(text.data(), text.data() + colon, face);
  if (ec != std::errc() || p != text.data() + colon) {
    throw Error(ErrorCode::kInvalidInput, "bad face index in point source '" + text + "'");
  }
  std::array<double, 3> bary{};
  std::string_view rest(text);
  rest.remove_prefix(colon + 1);
  for (int i = 0; i < 3; ++i) {
    const auto comma = rest.find(',');
    if ((i < 2) != (comma != std::string_view::npos)) {
      throw Error(ErrorCode::kInvalidInput,
                  "point source '" + text + "' needs exactly three barycentric weights");
    }
    bary[i] = parseDouble(rest.substr(0, comma), "point source '" + text + "'");
    if (i < 2) rest.remove_prefix(comma + 1);
  }
  return core::Source::atPoint(face, bary);
}

core::BoundaryCondition parseBoundary(const std::string& name) {
  if (name == "neumann") return core::BoundaryCondition::kNeumann;
  if (name == "dirichlet") return core::BoundaryCondition::kDirichlet;
  if (name == "average") return core::BoundaryCondition::kAverage;
  throw Error(ErrorCode::kInvalidInput, "unknown boundary condition '" + name + "'");
}

int runInfo(const InfoArgs& args) {
  std::optional<ProgressLine> progress(std::in_place, ProgressLine::stderrIsTerminal());
  progress->set("reading");
  const core::ReadResult read = load(args.mesh, args.format);
  progress->set("checking");
  const core::MeshReport r = core::makeReport(read.mesh, read.stats);
  progress.reset();
  nlohmann::ordered_json j;
  j["format"] = std::string(core::formatName(r.format));
  j["kind"] = r.point_cloud ? "point_cloud" : "mesh";
  if (r.point_cloud) {
    j["spacing"] = {{"mean", r.spacing.mean}, {"min", r.spacing.min}, {"max", r.spacing.max}};
  }
  j["vertices"] = r.vertices;
  j["faces"] = r.faces;
  j["components"] = r.topology.components;
  j["boundary_loops"] = r.topology.boundary_loops;
  j["boundary_edges"] = r.topology.boundary_edges;
  j["nonmanifold_edges"] = r.topology.nonmanifold_edges;
  j["nonmanifold_vertices"] = r.topology.nonmanifold_vertices;
  j["degenerate_faces"] = r.degenerate_faces;
  j["dropped_faces"] = r.dropped_faces;
  j["duplicate_faces"] = r.topology.duplicate_faces;
  j["unreferenced_vertices"] = r.topology.unreferenced_vertices;
  j["welded_vertices"] = r.welded_vertices;
  j["polygons_triangulated"] = r.polygons_triangulated;
  j["bbox_min"] = r.bbox_min;
  j["bbox_max"] = r.bbox_max;
  j["mean_edge_length"] = r.mean_edge_length;
  std::cout << j.dump(2) << "\n";
  return 0;
}

namespace {

std::vector<double> heatDistance(const core::Mesh& mesh, std::span<const core::Source> sources,
                                 const DistanceArgs& args, ProgressLine& progress) {
  core::PrepareOptions options;
  options.progress = progress.prepareCallback();
  options.time_factor = args.time_factor;
  options.boundary = parseBoundary(args.boundary);
  options.laplacian = core::LaplacianKind::kCotan;
  if (args.laplacian == "intrinsic_delaunay") {
    options.laplacian = core::LaplacianKind::kIntrinsicDelaunay;
  } else if (args.laplacian == "intrinsic_delaunay_refined") {
    options.laplacian = core::LaplacianKind::kIntrinsicDelaunayRefined;
  } else if (args.laplacian == "auto") {
    options.laplacian = core::LaplacianKind::kAuto;
  } else if (args.laplacian == "tufted") {
    options.laplacian = core::LaplacianKind::kTufted;
  }
  options.check_accuracy = args.method == "auto";
  const auto solver = core::HeatSolver::prepare(mesh, options);
  const core::AccuracyCheck& check = solver->stats().accuracy;
  if (check.checked && !check.within_bounds) {
    progress.set("exact propagation");
    return core::ExactGeodesics(mesh).distance(sources);
  }
  progress.set("solving");
  return solver->distance(sources);
}

// One distance a line (inf where unreachable), or float64 little-endian to
// a *.bin path; stdout when `path` is empty.
int writeDistances(const std::vector<double>& d, const std::string& path) {
  const bool binary = path.size() >= 4 && path.ends_with(".bin");
  if (binary) {
    static_assert(std::endian::native == std::endian::little,
                  "float64 output assumes little-endian");
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(d.data()),
              static_cast<std::streamsize>(d.size() * sizeof(double)));
    if (!out) throw Error(ErrorCode::kIo, "cannot write " + path);
    return 0;
  }
  std::string text;
  text.reserve(d.size() * 20);
  char buf[32];
  for (double x : d) {
    if (std::isinf(x)) {
      text += "inf\n";
      continue;
    }
    const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, x);  // shortest round-trip form
    text.append(buf, end);
    text += '\n';
  }
  if (path.empty()) {
    std::fwrite(text.data(), 1, text.size(), stdout);
    return std::ferror(stdout) ? 1 : 0;
  }
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw Error(ErrorCode::kIo, "cannot write " + path);
  return 0;
}

}  // namespace

int runDistance(const DistanceArgs& args) {
  std::vector<core::Source> sources;
  for (std::uint32_t v : args.vertex_sources) sources.push_back(core::Source::atVertex(v));
  for (const std::string& p : args.point_sources) sources.push_back(parsePointSource(p));
  if (sources.empty()) {
    throw Error(ErrorCode::kInvalidInput, "give at least one --source or --point");
  }
  // Reading, preparing and the query, on one line while they run (progress.h).
  std::optional<ProgressLine> progress(std::in_place, ProgressLine::stderrIsTerminal());
  progress->set("reading");
  const core::ReadResult read = load(args.mesh, args.format);
  if (args.method == "exact") progress->set("exact propagation");
  const std::vector<double> d = args.method == "exact"
                                    ? core::ExactGeodesics(read.mesh).distance(sources)
                                    : heatDistance(read.mesh, sources, args, *progress);
  progress.reset();  // cleared before any output
  return writeDistances(d, args.out);
}

int runGenerate(const GenerateArgs& args) {
  std::optional<ProgressLine> progress(std::in_place, ProgressLine::stderrIsTerminal());
  progress->set("generating");
  core::Mesh mesh;
  const int n = args.level;
  if (args.kind == "icosphere") {
    mesh = core::icosphere(n);
  } else if (args.kind == "torus") {
    mesh = core::torus(8 << std::min(n, 8), 4 << std::min(n, 8));
  } else if (args.kind == "grid") {
    mesh = core::grid(4 << std::min(n, 9), 4 << std::min(n, 9));
  } else if (args.kind == "cylinder") {
    mesh = core::cylinder(8 << std::min(n, 8), 4 << std::min(n, 8));
  } else {
    mesh = core::disk(2 << std::min(n, 9));
  }
  const auto format = core::formatFromExtension(args.out);
  if (!format)
    throw Error(ErrorCode::kUnsupportedFormat, "unknown extension of '" + args.out + "'");
  progress->set("writing");
  const std::string bytes = core::writeMesh(mesh, *format);
  std::ofstream out(args.out, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw Error(ErrorCode::kIo, "cannot write " + args.out);
  progress.reset();
  std::fprintf(stderr, "wrote %s: %zu vertices, %zu faces\n", args.out.c_str(), mesh.numVertices(),
               mesh.numFaces());
  return 0;
}

}  // namespace heatgeo::cli
