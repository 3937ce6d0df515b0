#include "heatgeo/server/requests.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "heatgeo/error.h"
#include "heatgeo/server/api_error.h"
#include "heatgeo/surface_locator.h"

namespace heatgeo::server {

namespace {

using nlohmann::json;

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& ch : out) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return out;
}

ApiError unsupported(const std::string& message) {
  return ApiError(415, core::errorCodeName(core::ErrorCode::kUnsupportedFormat), message);
}

ApiError outOfRange(const std::string& message) {
  return ApiError(422, core::errorCodeName(core::ErrorCode::kOutOfRange), message);
}

ApiError tooLarge(const std::string& message) {
  return ApiError(413, core::errorCodeName(core::ErrorCode::kTooLarge), message);
}

// A single query value; 400 when repeated.
std::optional<std::string> queryValue(const HttpRequest& req, const std::string& name) {
  auto [first, last] = req.query.equal_range(name);
  if (first == last) return std::nullopt;
  if (std::next(first) != last) throw badRequest("query parameter '" + name + "' is repeated");
  return first->second;
}

void rejectUnknownQuery(const HttpRequest& req, std::initializer_list<std::string_view> known) {
  for (const auto& [name, value] : req.query) {
    bool ok = false;
    for (auto k : known) ok = ok || name == k;
    if (!ok) throw badRequest("unknown query parameter '" + name + "'");
  }
}

std::uint32_t parseIndex(const json& j, const std::string& where, const char* what) {
  if (j.is_number_unsigned()) {
    const auto v = j.get<std::uint64_t>();
    if (v > std::numeric_limits<std::uint32_t>::max()) {
      throw outOfRange(where + ": " + what + " " + std::to_string(v) + " is out of range");
    }
    return static_cast<std::uint32_t>(v);
  }
  if (j.is_number_integer()) {
    throw outOfRange(where + ": " + what + " " + std::to_string(j.get<std::int64_t>()) +
                     " is negative");
  }
  throw badRequest(where + ": " + what + " must be a nonnegative integer");
}

core::Source parseSource(const json& j, const std::string& where) {
  if (j.is_number()) return core::Source::atVertex(parseIndex(j, where, "vertex index"));
  if (!j.is_object()) {
    throw badRequest(where +
                     ": expected a vertex index, {\"face\": f, \"bary\": [a, b, c]} or "
                     "{\"point\": [x, y, z]}");
  }
  if (j.contains("point")) {
    if (j.size() != 1) throw badRequest(where + ": a point source has the one key \"point\"");
    return core::Source::atPosition(parsePoint(j.at("point"), where + ".point"));
  }
  for (const auto& [key, value] : j.items()) {
    if (key != "face" && key != "bary") throw badRequest(where + ": unknown key '" + key + "'");
  }
  if (!j.contains("face") || !j.contains("bary")) {
    throw badRequest(where + ": a surface point needs both \"face\" and \"bary\"");
  }
  const auto face = parseIndex(j.at("face"), where + ".face", "face index");
  const json& b = j.at("bary");
  if (!b.is_array() || b.size() != 3) {
    throw badRequest(where + ".bary: expected an array of three numbers");
  }
  std::array<double, 3> bary{};
  for (std::size_t k = 0; k < 3; ++k) {
    if (!b[k].is_number())
      throw badRequest(where + ".bary[" + std::to_string(k) + "]: not a number");
    bary[k] = b[k].get<double>();
    if (!std::isfinite(bary[k]) || bary[k] < 0) {
      throw badRequest(where + ".bary[" + std::to_string(k) +
                       "]: weights must be finite and nonnegative");
    }
  }
  if (bary[0] + bary[1] + bary[2] <= 0) throw badRequest(where + ".bary: weights sum to zero");
  return core::Source::atPoint(face, bary);
}

}  // namespace

core::Vec3 parsePoint(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) throw badRequest(where + ": expected [x, y, z]");
  core::Vec3 p{};
  for (std::size_t k = 0; k < 3; ++k) {
    if (!j[k].is_number()) {
      throw badRequest(where + "[" + std::to_string(k) + "]: not a number");
    }
    p[k] = j[k].get<double>();
    if (!std::isfinite(p[k]) || std::abs(p[k]) > core::SurfaceLocator::kMaxCoordinate) {
      throw badRequest(where + "[" + std::to_string(k) +
                       "]: coordinates must be finite numbers of magnitude at most 1e30");
    }
  }
  return p;
}

json parseJsonBody(const HttpRequest& req, std::initializer_list<std::string_view> known) {
  rejectUnknownQuery(req, {});
  if (auto ct = req.header("content-type")) {
    const std::string type = lower(ct->substr(0, ct->find(';')));
    if (type != "application/json" && type != "application/x-www-form-urlencoded" &&
        type != "text/plain") {
      throw unsupported("query bodies are JSON (Content-Type: application/json), got '" + *ct +
                        "'");
    }
  }
  json body;
  try {
    body = json::parse(req.body);
  } catch (const json::exception& e) {
    throw badRequest(std::string("malformed JSON: ") + e.what());
  }
  if (!body.is_object()) throw badRequest("the body must be a JSON object");
  for (const auto& [key, value] : body.items()) {
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string list;
      for (auto k : known) list += (list.empty() ? "" : ", ") + std::string(k);
      throw badRequest("unknown key '" + key + "' (expected " + list + ")");
    }
  }
  return body;
}

bool wantsBinary(const HttpRequest& req) {
  const auto accept = req.header("accept");
  return accept && lower(*accept).find("application/octet-stream") != std::string::npos;
}

DistanceMethod parseMethod(const json& m) {
  if (m == "exact") return DistanceMethod::kExact;
  if (m == "heat") return DistanceMethod::kHeat;
  if (m != "auto") {
    throw badRequest("method must be \"auto\", \"heat\" or \"exact\", got " + m.dump());
  }
  return DistanceMethod::kAuto;
}

std::vector<core::Source> parseSourceList(const json& j, const std::string& where,
                                          std::size_t max_count, std::string_view flag) {
  if (!j.is_array()) throw badRequest(where + ": expected an array");
  if (j.empty()) throw badRequest(where + ": must not be empty");
  if (j.size() > max_count) {
    throw tooLarge(where + ": " + std::to_string(j.size()) + " entries, more than the limit of " +
                   std::to_string(max_count) + " (" + std::string(flag) + ")");
  }
  std::vector<core::Source> out;
  out.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) {
    out.push_back(parseSource(j[i], where + "[" + std::to_string(i) + "]"));
  }
  return out;
}

namespace {

// Whether a Prefer header (RFC 7240: comma-separated preferences, each a
// token with optional "=value" and ";" parameters) asks for respond-async.
bool prefersRespondAsync(std::string_view header) {
  std::size_t start = 0;
  while (start <= header.size()) {
    const std::size_t comma = std::min(header.find(',', start), header.size());
    std::string_view item = header.substr(start, comma - start);
    item = item.substr(0, std::min(item.find(';'), item.size()));
    item = item.substr(0, std::min(item.find('='), item.size()));
    while (!item.empty() && (item.front() == ' ' || item.front() == '\t')) item.remove_prefix(1);
    while (!item.empty() && (item.back() == ' ' || item.back() == '\t')) item.remove_suffix(1);
    if (lower(item) == "respond-async") return true;
    start = comma + 1;
  }
  return false;
}

}  // namespace

std::optional<core::MeshFormat> formatFromContentType(std::string_view content_type) {
  std::string type = lower(content_type.substr(0, content_type.find(';')));
  while (!type.empty() && (type.back() == ' ' || type.back() == '\t')) type.pop_back();
  if (type.empty() || type == "application/octet-stream" || type == "text/plain" ||
      type == "application/x-www-form-urlencoded") {
    return core::MeshFormat::kAuto;  // curl --data-binary sends the last one
  }
  const auto slash = type.find('/');
  if (slash == std::string::npos) return std::nullopt;
  std::string sub = type.substr(slash + 1);
  for (std::string_view prefix : {"x-", "vnd."}) {
    if (sub.rfind(prefix, 0) == 0) sub = sub.substr(prefix.size());
  }
  if (sub == "sla") return core::MeshFormat::kStl;  // application/sla, the registered STL type
  if (sub == "raw" || sub == "auto") return std::nullopt;
  return core::formatFromName(sub);
}

UploadRequest parseUploadRequest(const HttpRequest& req) {
  rejectUnknownQuery(req, {"format", "time_factor", "boundary", "laplacian"});
  UploadRequest out;
  out.body = req.body;
  out.authorization = req.header("authorization").value_or("");
  if (auto prefer = req.header("prefer")) out.respond_async = prefersRespondAsync(*prefer);
  if (auto name = queryValue(req, "format")) {
    if (lower(*name) == "auto") {
      out.format = core::MeshFormat::kAuto;
    } else if (auto f = core::formatFromName(*name)) {
      out.format = *f;
    } else {
      throw unsupported("unknown format '" + *name +
                        "' (known: off, obj, ply, stl, json, raw, xyz)");
    }
  } else if (auto ct = req.header("content-type")) {
    auto f = formatFromContentType(*ct);
    if (!f) {
      throw unsupported("Content-Type '" + *ct +
                        "' names no mesh format; use application/octet-stream to sniff, or "
                        "?format=off|obj|ply|stl|json|raw");
    }
    out.format = *f;
  }
  if (auto tf = queryValue(req, "time_factor")) {
    double v = 0;
    const auto res = std::from_chars(tf->data(), tf->data() + tf->size(), v);
    if (res.ec != std::errc() || res.ptr != tf->data() + tf->size() || !std::isfinite(v) ||
        v <= 0) {
      throw badRequest("time_factor must be a positive number, got '" + *tf + "'");
    }
    out.options.time_factor = v;
  }
  if (auto b = queryValue(req, "boundary")) {
    if (!parseBoundary(*b, out.options.boundary)) {
      throw badRequest("boundary must be neumann, dirichlet or average, got '" + *b + "'");
    }
  }
  if (auto l = queryValue(req, "laplacian")) {
    if (!parseLaplacian(*l, out.options.laplacian)) {
      throw badRequest(
          "laplacian must be auto, cotan, intrinsic_delaunay, "
          "intrinsic_delaunay_refined or tufted, got '" +
          *l + "'");
    }
  }
  if (req.body.empty()) throw badRequest("the request body is empty: send the mesh file");
  return out;
}

DistanceRequest parseDistanceRequest(const HttpRequest& req, const Limits& limits) {
  DistanceRequest out;
  if (auto it = req.path_params.find("id"); it != req.path_params.end()) out.mesh_id = it->second;
  out.binary = wantsBinary(req);
  const json body = parseJsonBody(req, {"sources", "source_sets", "targets", "method"});
  if (body.contains("method")) out.method = parseMethod(body["method"]);
  const bool has_sources = body.contains("sources");
  const bool has_sets = body.contains("source_sets");
  if (has_sources == has_sets)
    throw badRequest("give exactly one of \"sources\" and \"source_sets\"");
  if (has_sources) {
    out.sets.push_back(parseSourceList(body["sources"], "sources", limits.max_sources));
  } else {
    const json& sets = body["source_sets"];
    if (!sets.is_array() || sets.empty()) {
      throw badRequest("source_sets: expected a nonempty array of source arrays");
    }
    if (sets.size() > limits.max_batch) {
      throw tooLarge("source_sets: " + std::to_string(sets.size()) +
                     " sets, more than the limit of " + std::to_string(limits.max_batch) +
                     " (--max-batch)");
    }
    out.batched = true;
    for (std::size_t k = 0; k < sets.size(); ++k) {
      out.sets.push_back(
          parseSourceList(sets[k], "source_sets[" + std::to_string(k) + "]", limits.max_sources));
    }
  }
  if (body.contains("targets")) {
    out.has_targets = true;
    out.targets = parseSourceList(body["targets"], "targets", limits.max_sources);
  }
  return out;
}

PathRequest parsePathRequest(const HttpRequest& req, const Limits& limits) {
  PathRequest out;
  if (auto it = req.path_params.find("id"); it != req.path_params.end()) out.mesh_id = it->second;
  const json body = parseJsonBody(req, {"source", "targets", "method"});
  if (body.contains("method")) out.method = parseMethod(body["method"]);
  if (!body.contains("source")) throw badRequest("\"source\" is required");
  if (!body.contains("targets")) throw badRequest("\"targets\" is required");
  out.source = parseSource(body["source"], "source");
  const json& targets = body["targets"];
  if (!targets.is_array()) throw badRequest("targets: expected an array");
  if (targets.empty()) throw badRequest("targets: must not be empty");
  if (targets.size() > limits.max_path_targets) {
    throw tooLarge("targets: " + std::to_string(targets.size()) +
                   " entries, more than the limit of " + std::to_string(limits.max_path_targets) +
                   " (--max-path-targets)");
  }
  out.targets.reserve(targets.size());
  for (std::size_t i = 0; i < targets.size(); ++i) {
    out.targets.push_back(parseSource(targets[i], "targets[" + std::to_string(i) + "]"));
  }
  return out;
}

void checkAgainstMesh(const DistanceRequest& req, const core::HeatSolver& solver) {
  for (const auto& set : req.sets) solver.checkSources(set);
  for (std::size_t i = 0; i < req.targets.size(); ++i) {
    const auto& t = req.targets[i];
    const std::string where = "targets[" + std::to_string(i) + "]: ";
    if (t.kind == core::Source::Kind::kVertex && t.vertex >= solver.numVertices()) {
      throw core::Error(core::ErrorCode::kOutOfRange,
                        where + "vertex " + std::to_string(t.vertex) + " is out of range (" +
                            std::to_string(solver.numVertices()) + " vertices)");
    }
    if (t.kind == core::Source::Kind::kPosition) continue;  // checked when parsed
    if (t.kind != core::Source::Kind::kVertex && t.point.face >= solver.numFaces()) {
      throw core::Error(core::ErrorCode::kOutOfRange,
                        where + "face " + std::to_string(t.point.face) + " is out of range (" +
                            std::to_string(solver.numFaces()) + " faces)");
    }
  }
}

}  // namespace heatgeo::server
