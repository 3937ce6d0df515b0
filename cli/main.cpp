#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "commands.h"
#include "heatgeo/error.h"
#include "heatgeo/process_init.h"
#include "table_commands.h"

int main(int argc, char** argv) {
  heatgeo::core::initProcessThreading();
  using namespace heatgeo::cli;
  CLI::App app{"heatgeo: geodesic distances on triangle meshes with the heat method"};
  app.require_subcommand(1);

  InfoArgs info;
  auto* info_cmd = app.add_subcommand("info", "Print a JSON validation report of a mesh");
  info_cmd->add_option("mesh", info.mesh, "Mesh file (OFF, OBJ, PLY, STL, JSON, raw)")->required();
  info_cmd->add_option("--format", info.format, "Format name; default: from the extension");

  DistanceArgs dist;
  auto* dist_cmd = app.add_subcommand("distance", "Geodesic distance from sources to every vertex");
  dist_cmd->add_option("mesh", dist.mesh, "Mesh file")->required();
  dist_cmd->add_option("--format", dist.format, "Format name; default: from the extension");
  dist_cmd->add_option("--source", dist.vertex_sources, "Source vertex index (repeatable)");
  dist_cmd->add_option("--point", dist.point_sources,
                       "Source surface point F:b0,b1,b2 (face, barycentric; repeatable)");
  dist_cmd
      ->add_option("--time-factor", dist.time_factor,
                   "m in t = m h^2 (0.15 m h^2 on a refined mesh of under 50k vertices)")
      ->check(CLI::PositiveNumber);
  dist_cmd->add_option("--boundary", dist.boundary, "neumann | dirichlet | average")
      ->check(CLI::IsMember({"neumann", "dirichlet", "average"}));
  dist_cmd
      ->add_option("--laplacian", dist.laplacian,
                   "auto | cotan | intrinsic_delaunay | intrinsic_delaunay_refined | tufted")
      ->check(CLI::IsMember(
          {"auto", "cotan", "intrinsic_delaunay", "intrinsic_delaunay_refined", "tufted"}));
  dist_cmd
      ->add_option("--method", dist.method,
                   "auto (default: exact where prepare's check finds the heat method over 0.8% "
                   "mean or 1.6% max error on a mesh of 1k-10k vertices, else heat) | heat (the "
                   "heat method) | exact (exact polyhedral geodesics: slower; --time-factor, "
                   "--boundary and --laplacian do not apply)")
      ->check(CLI::IsMember({"auto", "heat", "exact"}));
  dist_cmd->add_option("--out", dist.out,
                       "Output file: one distance per line ('inf' if unreachable), or float64 "
                       "little-endian if it ends in .bin; default stdout");

  PathArgs path;
  auto* path_cmd =
      app.add_subcommand("path", "Geodesic paths on the surface from a source to targets, as JSON");
  path_cmd->add_option("mesh", path.mesh, "Mesh file")->required();
  path_cmd->add_option("--format", path.format, "Format name; default: from the extension");
  path_cmd->add_option("--source", path.source, "Vertex index or surface point F:b0,b1,b2")
      ->required();
  path_cmd->add_option("--target", path.targets, "Vertex index or F:b0,b1,b2 (repeatable)")
      ->required();
  path_cmd->add_option("--out", path.out, "Output JSON file; default stdout");

  GenerateArgs gen;
  auto* gen_cmd = app.add_subcommand("generate", "Write a procedural mesh");
  gen_cmd->add_option("kind", gen.kind, "icosphere | torus | grid | cylinder | disk")
      ->required()
      ->check(CLI::IsMember({"icosphere", "torus", "grid", "cylinder", "disk"}));
  gen_cmd->add_option("--level", gen.level, "Icosphere level, or resolution of the others")
      ->check(CLI::Range(0, 12));
  gen_cmd->add_option("--out", gen.out, "Output file; the format follows the extension")
      ->required();

  KeygenArgs keygen;
  auto* keygen_cmd = app.add_subcommand(
      "keygen", "Print a new API key and its line for heatgeo-server's --api-keys file");
  keygen_cmd->add_option("name", keygen.name, "Client name (its namespace)")->required();
  keygen_cmd->add_option("--role", keygen.role, "read | write | admin")
      ->check(CLI::IsMember({"read", "write", "admin"}))
      ->capture_default_str();

  TableCommands tables;
  addTableCommands(app, tables);

  CLI11_PARSE(app, argc, argv);
  try {
    if (auto rc = tables.run()) return *rc;
    if (*info_cmd) return runInfo(info);
    if (*dist_cmd) return runDistance(dist);
    if (*path_cmd) return runPath(path);
    if (*gen_cmd) return runGenerate(gen);
    if (*keygen_cmd) return runKeygen(keygen);
  } catch (const heatgeo::core::Error& e) {
    std::fprintf(stderr, "heatgeo: %s: %s\n",
                 std::string(heatgeo::core::errorCodeName(e.code())).c_str(), e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "heatgeo: %s\n", e.what());
    return 1;
  }
  return 2;
}
