// Requests parsed into typed structs (after OSRM's *_parameters.hpp): every
// handler input is validated here, with errors that say where (400 for
// malformed input, 415 for an unknown format, 422 for indices out of range).
#pragma once

#include <nlohmann/json.hpp>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "heatgeo/heat_solver.h"
#include "heatgeo/io.h"
#include "heatgeo/server/config.h"
#include "heatgeo/server/http_types.h"
#include "heatgeo/server/mesh_id.h"

namespace heatgeo::server {

struct UploadRequest {
  std::string_view body;  // the mesh file, decoded (views HttpRequest::body)
  core::MeshFormat format = core::MeshFormat::kAuto;  // kAuto: sniff
  MeshOptions options;
  // The client's Authorization header, passed on when the mesh's owner is
  // asked to prepare it through the balancer (docs/deployment.md).
  std::string authorization;
  // Prefer: respond-async (RFC 7240): answer 202 once stored, prepare after.
  bool respond_async = false;
};

// Format from the `format` query parameter, else Content-Type, else sniffing;
// options from `time_factor` and `boundary`. Throws ApiError.
UploadRequest parseUploadRequest(const HttpRequest& req);

// The format a Content-Type names: kAuto for generic types
// (application/octet-stream, text/plain, none), nullopt for unknown ones.
std::optional<core::MeshFormat> formatFromContentType(std::string_view content_type);

// How distances are computed: the heat method on the prepared solver, or
// exact polyhedral geodesics (core/include/heatgeo/exact_geodesics.h), or
// (kAuto, the default) whichever the mesh's accuracy check chose
// (resolveMethod, exact_query.h).
enum class DistanceMethod { kAuto, kHeat, kExact };
// "method": "auto", "heat" or "exact" (on /distance, /path and /table); else ApiError 400.
DistanceMethod parseMethod(const nlohmann::json& m);

struct DistanceRequest {
  std::string mesh_id;
  DistanceMethod method = DistanceMethod::kAuto;  // "method": "auto" | "heat" | "exact"
  // One set for "sources"; several for "source_sets" (batched).
  std::vector<std::vector<core::Source>> sets;
  bool batched = false;
  // Empty unless "targets" was given: then distances only there, in this order.
  std::vector<core::Source> targets;
  bool has_targets = false;
  bool binary = false;  // Accept: application/octet-stream
};

// Parses {"sources": [...]} or {"source_sets": [[...], ...]}, optional
// "targets" and "method" ("auto", the default, "heat" or "exact"). A source or target is a vertex index or {"face": f, "bary": [a, b, c]}.
// Checks counts against `limits`; index ranges are checked against the mesh
// by checkAgainstMesh (422). Throws ApiError.
DistanceRequest parseDistanceRequest(const HttpRequest& req, const Limits& limits);

// A point [x, y, z]: three finite numbers (400 otherwise), `where` naming it
// in errors.
core::Vec3 parsePoint(const nlohmann::json& j, const std::string& where);
// A nonempty array of sources (as above, or {"point": [x, y, z]}) of at
// most `max_count` (413 naming `flag` beyond it). Throws ApiError.
std::vector<core::Source> parseSourceList(const nlohmann::json& j, const std::string& where,
                                          std::size_t max_count,
                                          std::string_view flag = "--max-sources");

// The one check of a query's sources and targets against its mesh: every
// vertex and face index in range (core::Error kOutOfRange, naming where).
void checkAgainstMesh(const DistanceRequest& req, const core::HeatSolver& solver);

// POST /v1/meshes/{id}/path: {"source": S, "targets": [T, ...]}, each a
// vertex index or {"face": f, "bary": [a, b, c]}; at most
// limits.max_path_targets targets (413), at least one (400).
// A query's JSON body as an object whose keys are all in `known`, with no
// query string and a JSON (or unspecified) Content-Type. Throws ApiError
// (400, or 415 for another Content-Type).
nlohmann::json parseJsonBody(const HttpRequest& req, std::initializer_list<std::string_view> known);
// Accept asks for application/octet-stream (float32 bodies).
bool wantsBinary(const HttpRequest& req);

struct PathRequest {
  std::string mesh_id;
  core::Source source;
  std::vector<core::Source> targets;
  DistanceMethod method = DistanceMethod::kAuto;  // the field traced: "auto" | "heat" | "exact"
};
PathRequest parsePathRequest(const HttpRequest& req, const Limits& limits);

}  // namespace heatgeo::server
