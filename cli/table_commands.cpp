#include "table_commands.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "heatgeo/error.h"
#include "heatgeo/exact_geodesics.h"
#include "heatgeo/io.h"

namespace heatgeo::cli {
namespace {

using core::Error;
using core::ErrorCode;

core::Mesh loadMesh(const std::string& path, const std::string& format) {
  core::MeshFormat fmt = core::MeshFormat::kAuto;
  if (!format.empty()) {
    const auto parsed = core::formatFromName(format);
    if (!parsed) throw Error(ErrorCode::kUnsupportedFormat, "unknown format '" + format + "'");
    fmt = *parsed;
  }
  core::ReadLimits limits;
  limits.point_clouds = true;  // a file without faces is a point cloud
  return core::readMeshFile(path, fmt, limits).mesh;
}

// The shortest decimal that round-trips, or null for inf.
void appendNumber(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

void appendArray(std::string& out, const double* v, std::size_t n) {
  out += '[';
  for (std::size_t i = 0; i < n; ++i) {
    if (i) out += ',';
    appendNumber(out, v[i]);
  }
  out += ']';
}

std::vector<core::Vec3> readPoints(const NearestArgs& args) {
  std::vector<core::Vec3> points;
  for (const auto& p : args.points) points.push_back(parsePosition(p));
  if (!args.points_file.empty()) {
    std::ifstream in(args.points_file);
    if (!in) throw Error(ErrorCode::kIo, "cannot read " + args.points_file);
    std::string line;
    while (std::getline(in, line)) {
      std::replace(line.begin(), line.end(), ',', ' ');
      std::istringstream fields(line);
      std::vector<std::string> parts{std::istream_iterator<std::string>(fields), {}};
      if (parts.empty() || parts[0][0] == '#') continue;
      if (parts.size() != 3) {
        throw Error(ErrorCode::kInvalidInput, args.points_file + ": '" + line + "' is not x y z");
      }
      points.push_back(parsePosition(parts[0] + "," + parts[1] + "," + parts[2]));
    }
  }
  if (points.empty()) throw Error(ErrorCode::kInvalidInput, "give --point x,y,z or --points-file");
  return points;
}

void writeText(const std::string& path, const std::string& text) {
  if (path.empty()) {
    std::fwrite(text.data(), 1, text.size(), stdout);
    return;
  }
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw Error(ErrorCode::kIo, "cannot write " + path);
}

}  // namespace

core::Vec3 parsePosition(const std::string& text) {
  core::Vec3 p{};
  std::string_view rest(text);
  for (int i = 0; i < 3; ++i) {
    const auto comma = rest.find(',');
    if ((i < 2) != (comma != std::string_view::npos)) {
      throw Error(ErrorCode::kInvalidInput, "point '" + text + "' is not x,y,z");
    }
    const std::string_view part = rest.substr(0, comma);
    const auto [ptr, ec] = std::from_chars(part.data(), part.data() + part.size(), p[i]);
    if (ec != std::errc() || ptr != part.data() + part.size() || !std::isfinite(p[i])) {
      throw Error(ErrorCode::kInvalidInput,
                  "point '" + text + "': coordinates must be finite numbers");
    }
    if (i < 2) rest.remove_prefix(comma + 1);
  }
  return p;
}

core::Source parseTableSource(const std::string& text) {
  if (text.find(':') != std::string::npos) return parsePointSource(text);
  if (text.find(',') != std::string::npos) return core::Source::atPosition(parsePosition(text));
  std::uint32_t v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size()) {
    throw Error(ErrorCode::kInvalidInput,
                "source '" + text + "' is not a vertex V, a surface point F:b0,b1,b2 or x,y,z");
  }
  return core::Source::atVertex(v);
}

int runNearest(const NearestArgs& args) {
  const std::vector<core::Vec3> points = readPoints(args);
  const auto solver = core::HeatSolver::prepare(loadMesh(args.mesh, args.format));
  const auto found = solver->nearest(points);
  std::string out = "{\"points\":[";
  for (std::size_t i = 0; i < found.size(); ++i) {
    out += i ? ",{" : "{";
    if (found[i].vertex) {  // a point cloud: its nearest point
      out += "\"vertex\":" + std::to_string(*found[i].vertex);
    } else {
      out += "\"face\":" + std::to_string(found[i].point.face) + ",\"bary\":";
      appendArray(out, found[i].point.bary.data(), 3);
    }
    out += ",\"xyz\":";
    appendArray(out, found[i].xyz.data(), 3);
    out += ",\"distance\":";
    appendNumber(out, found[i].distance);
    out += '}';
  }
  out += "]}\n";
  writeText(args.out, out);
  return 0;
}

int runTable(const TableArgs& args) {
  std::vector<core::Source> sources, targets;
  for (const auto& s : args.sources) sources.push_back(parseTableSource(s));
  for (const auto& t : args.targets) targets.push_back(parseTableSource(t));
  if (sources.empty()) throw Error(ErrorCode::kInvalidInput, "give at least one --source");
  if (targets.empty()) targets = sources;
  core::PrepareOptions options;
  options.check_accuracy = args.method == "auto";
  const auto solver = core::HeatSolver::prepare(loadMesh(args.mesh, args.format), options);
  sources = solver->resolve(sources);
  targets = solver->resolve(targets);
  const core::AccuracyCheck& check = solver->stats().accuracy;
  std::optional<core::ExactGeodesics> exact;
  if (args.method == "exact" || (check.checked && !check.within_bounds)) {
    exact.emplace(solver->mesh());
  }
  const bool binary = args.out.ends_with(".bin");
  if (binary && std::endian::native != std::endian::little) {
    throw Error(ErrorCode::kIo, "float32 output assumes little-endian");
  }
  std::ofstream file;
  if (!args.out.empty()) {
    file.open(args.out, std::ios::binary);
    if (!file) throw Error(ErrorCode::kIo, "cannot write " + args.out);
  }
  std::ostream& out = args.out.empty() ? std::cout : file;
  if (!binary) {
    out << "{\"rows\":" << sources.size() << ",\"cols\":" << targets.size() << ",\"distances\":[";
  }
  std::vector<double> row(targets.size());
  std::vector<float> row32(targets.size());
  // A chunk of rows a distanceBatch, written and freed before the next.
  for (std::size_t begin = 0; begin < sources.size(); begin += args.chunk) {
    const std::size_t end = std::min(sources.size(), begin + args.chunk);
    std::vector<std::vector<core::Source>> sets;
    for (std::size_t i = begin; i < end; ++i) sets.push_back({sources[i]});
    std::vector<std::vector<double>> fields;
    if (exact) {
      for (const auto& set : sets) fields.push_back(exact->distance(set));
    } else {
      fields = solver->distanceBatch(sets);
    }
    for (std::size_t r = 0; r < fields.size(); ++r) {
      for (std::size_t c = 0; c < targets.size(); ++c) {
        const core::Source& t = targets[c];
        row[c] = t.kind == core::Source::Kind::kVertex ? fields[r][t.vertex]
                                                       : solver->evaluate(fields[r], t.point);
      }
      if (binary) {
        std::transform(row.begin(), row.end(), row32.begin(),
                       [](double d) { return static_cast<float>(d); });
        out.write(reinterpret_cast<const char*>(row32.data()),
                  static_cast<std::streamsize>(row32.size() * sizeof(float)));
      } else {
        std::string text = begin + r ? "," : "";
        appendArray(text, row.data(), row.size());
        out << text;
      }
    }
  }
  if (!binary) out << "]}\n";
  out.flush();
  if (!out) throw Error(ErrorCode::kIo, "cannot write " + (args.out.empty() ? "stdout" : args.out));
  if (binary) {
    std::printf("{\"rows\":%zu,\"cols\":%zu,\"out\":\"%s\",\"dtype\":\"float32\"}\n",
                sources.size(), targets.size(), args.out.c_str());
  }
  return 0;
}

void addTableCommands(CLI::App& app, TableCommands& c) {
  c.nearest = app.add_subcommand("nearest", "Closest surface points to points in space (JSON)");
  c.nearest->add_option("mesh", c.nearest_args.mesh, "Mesh file")->required();
  c.nearest->add_option("--format", c.nearest_args.format,
                        "Format name; default: from the extension");
  c.nearest->add_option("--point", c.nearest_args.points, "A point x,y,z (repeatable)");
  c.nearest->add_option("--points-file", c.nearest_args.points_file,
                        "A file of points, one 'x y z' (or x,y,z) a line");
  c.nearest->add_option("--out", c.nearest_args.out, "Output file; default stdout");

  c.table = app.add_subcommand("table", "Distances from each source alone to every target");
  c.table->add_option("mesh", c.table_args.mesh, "Mesh file")->required();
  c.table->add_option("--format", c.table_args.format, "Format name; default: from the extension");
  c.table->add_option("--source", c.table_args.sources,
                      "A row: vertex V, surface point F:b0,b1,b2 or position x,y,z (repeatable)");
  c.table->add_option("--target", c.table_args.targets,
                      "A column, as --source (repeatable); default: the sources");
  c.table->add_option("--out", c.table_args.out,
                      "Output file: JSON, or float32 little-endian row-major if it ends in .bin "
                      "(the shape then printed as JSON); default: JSON on stdout");
  c.table
      ->add_option("--method", c.table_args.method,
                   "auto (default: as distance's) | heat (the heat method) | exact (exact "
                   "polyhedral geodesics, a run per row)")
      ->check(CLI::IsMember({"auto", "heat", "exact"}));
  c.table->add_option("--chunk", c.table_args.chunk, "Rows solved together")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

std::optional<int> TableCommands::run() const {
  if (*nearest) return runNearest(nearest_args);
  if (*table) return runTable(table_args);
  return std::nullopt;
}

}  // namespace heatgeo::cli
