#include "heatgeo/server/responses.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdio>
#include <random>

#include "heatgeo/server/codec.h"
#include "heatgeo/server/json_out.h"

namespace heatgeo::server {

using nlohmann::json;

HttpResponse jsonResponse(int status, const json& body) {
  HttpResponse res;
  res.status = status;
  res.body = body.dump(-1, ' ', false, json::error_handler_t::replace);
  res.body.push_back('\n');
  return res;
}

json methodJson(const MethodInfo& m) {
  json out = m.exact ? json{{"name", "exact"}}
                     : json{{"name", "heat"}, {"laplacian", m.laplacian}, {"time_step", m.time_step}};
  out["chosen_by"] = m.automatic ? "auto" : "request";
  return out;
}

std::string methodHeader(const MethodInfo& m) {
  if (m.exact) return "exact";
  std::string t;
  appendNumber(t, m.time_step);
  return "heat; laplacian=" + m.laplacian + "; time_step=" + t;
}

HttpResponse binaryDistanceResponse(const DistanceFields& d) {
  HttpResponse res;
  const std::size_t count = d.fields.front().size();
  res.content_type = "application/octet-stream";
  res.body.reserve(4 * count * d.fields.size());
  std::string maxes;
  for (const auto& f : d.fields) {
    appendFloat32Le(res.body, f);
    if (!maxes.empty()) maxes += ',';
    std::string num;
    appendNumber(num, maxFinite(f));
    maxes += num;
  }
  res.setHeader("X-Heatgeo-Count", std::to_string(count));
  res.setHeader("X-Heatgeo-Fields", std::to_string(d.fields.size()));
  res.setHeader("X-Heatgeo-Max-Distance", maxes);
  res.setHeader("X-Heatgeo-Solve-Ms", std::to_string(d.solve_ms));
  res.setHeader("X-Heatgeo-Cache", d.cache_hit ? "hit" : "miss");
  res.setHeader("X-Heatgeo-Method", methodHeader(d.method));
  return res;
}

HttpResponse jsonDistanceResponse(const DistanceFields& d) {
  HttpResponse res;
  const std::size_t count = d.fields.front().size();
  std::string& out = res.body;
  out.reserve(64 + d.fields.size() * (count * 20 + 64));
  out += "{\"id\":";
  appendString(out, d.id);
  out += ",\"vertices\":" + std::to_string(d.vertices);
  out += ",\"count\":" + std::to_string(count);
  auto appendField = [&out](const std::vector<double>& f) {
    out += "\"distances\":";
    appendNumberArray(out, f);
    out += ",\"max_distance\":";
    appendNumber(out, maxFinite(f));
  };
  if (d.batched) {
    out += ",\"fields\":[";
    for (std::size_t k = 0; k < d.fields.size(); ++k) {
      out += k == 0 ? "{" : ",{";
      appendField(d.fields[k]);
      out += "}";
    }
    out += "]";
  } else {
    out += ",";
    appendField(d.fields.front());
  }
  out += ",\"method\":";
  out += methodJson(d.method).dump();
  out += ",\"cache\":";
  out += d.cache_hit ? "\"hit\"" : "\"miss\"";
  out += ",\"timing\":{\"prepare_ms\":";
  appendNumber(out, d.prepare_ms);
  out += ",\"queue_ms\":";
  appendNumber(out, d.queue_ms);
  out += ",\"solve_ms\":";
  appendNumber(out, d.solve_ms);
  out += ",\"total_ms\":";
  appendNumber(out, d.total_ms);
  out += "}}\n";
  return res;
}

json optionsJson(const MeshOptions& o) {
  return {{"time_factor", o.time_factor},
          {"boundary", boundaryName(o.boundary)},
          {"laplacian", laplacianName(o.laplacian)}};
}

HttpResponse noContent() {
  HttpResponse res;
  res.status = 204;
  res.content_type.clear();
  return res;
}

std::string sanitizeForLog(std::string_view s) {
  std::string out;
  out.reserve(std::min<std::size_t>(s.size(), 256));
  for (char ch : s.substr(0, 256)) {
    const auto c = static_cast<unsigned char>(ch);
    out.push_back(c < 0x20 || c == 0x7f || c == '"' ? '?' : ch);
  }
  return out;
}

std::string requestIdFor(const std::optional<std::string>& client_value) {
  if (client_value && !client_value->empty() && client_value->size() <= 64) {
    bool ok = true;
    for (char ch : *client_value) {
      ok = ok && (std::isalnum(static_cast<unsigned char>(ch)) || ch == '-');
    }
    if (ok) return *client_value;
  }
  static const std::uint64_t prefix = [] {
    std::random_device rd;
    return (std::uint64_t{rd()} << 32) ^ rd();
  }();
  static std::atomic<std::uint64_t> counter{0};
  char buf[40];
  std::snprintf(buf, sizeof buf, "%012llx-%08llx",
                static_cast<unsigned long long>(prefix & 0xffffffffffffULL),
                static_cast<unsigned long long>(counter.fetch_add(1) & 0xffffffffULL));
  return buf;
}

HttpResponse errorResponse(const ApiError& e) {
  HttpResponse res;
  res.status = e.status();
  res.body = errorBody(e.code(), e.what());
  if (e.retryAfter() > 0) res.setHeader("Retry-After", std::to_string(e.retryAfter()));
  for (const auto& [name, value] : e.headers()) res.setHeader(name, value);
  return res;
}

HttpResponse ResponseEncoder::exceptionResponse(std::exception_ptr ep, const HttpRequest& req) {
  auto mapped = toApiError(ep);
  if (!mapped.internal_detail.empty()) {
    spdlog::error("request_id={} method={} path=\"{}\" status={} detail=\"{}\"", req.request_id,
                  req.method, sanitizeForLog(req.path), mapped.error.status(),
                  sanitizeForLog(mapped.internal_detail));
  }
  if (mapped.error.code() == codes::kOverloaded) metrics_.overloaded();
  return errorResponse(mapped.error);
}

HttpResponse ResponseEncoder::preflight(const HttpRequest& req, const RouteMatch& match) const {
  HttpResponse res;
  res.status = 204;
  res.content_type.clear();
  std::string allow;
  for (const auto& m : match.allowed) allow += m + ", ";
  if (allow.find("GET") != std::string::npos) allow += "HEAD, ";
  allow += "OPTIONS";
  res.setHeader("Allow", allow);
  const auto origin = req.header("origin");
  if (origin && originAllowed(*origin) && req.header("access-control-request-method")) {
    res.setHeader("Access-Control-Allow-Methods", allow);
    res.setHeader("Access-Control-Allow-Headers",
                  "Authorization, Content-Type, Accept, Accept-Encoding, Content-Encoding, "
                  "X-Request-Id, Prefer");
    res.setHeader("Access-Control-Max-Age", "600");
  }
  return res;
}

bool ResponseEncoder::originAllowed(const std::string& origin) const {
  for (const auto& o : config_.cors_origins) {
    if (o == "*" || o == origin) return true;
  }
  return false;
}

void ResponseEncoder::finish(const HttpRequest& req, HttpResponse& res,
                             std::string_view route_template, Clock::time_point received) {
  res.setHeader("X-Request-Id", req.request_id);
  if (!config_.replica_name.empty()) res.setHeader("X-Heatgeo-Replica", config_.replica_name);
  if (auto origin = req.header("origin"); origin && originAllowed(*origin)) {
    const bool any = std::find(config_.cors_origins.begin(), config_.cors_origins.end(), "*") !=
                     config_.cors_origins.end();
    res.setHeader("Access-Control-Allow-Origin", any ? "*" : *origin);
    if (!any) res.setHeader("Vary", "Origin");
    res.setHeader("Access-Control-Expose-Headers",
                  "X-Request-Id, Retry-After, Location, WWW-Authenticate, X-Heatgeo-Count, "
                  "X-Heatgeo-Fields, X-Heatgeo-Max-Distance, X-Heatgeo-Replica, "
                  "X-Heatgeo-Method, X-Heatgeo-Rows, X-Heatgeo-Cols, Preference-Applied");
  }
  if (res.body.size() >= 1024 && !res.header("Content-Encoding") && req.method != "HEAD") {
    if (auto ae = req.header("accept-encoding"); ae && acceptsGzip(*ae)) {
      res.body = gzipCompress(res.body);
      res.setHeader("Content-Encoding", "gzip");
      auto vary = res.header("Vary");
      res.setHeader("Vary", vary ? *vary + ", Accept-Encoding" : "Accept-Encoding");
    }
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - received).count();
  metrics_.observeRequest(route_template, req.method, res.status, seconds);
  spdlog::info(
      "request_id={} remote={} method={} path=\"{}\" route={} status={} bytes_in={} "
      "bytes_out={} duration_ms={:.3f}",
      req.request_id, req.remote.empty() ? "-" : req.remote, sanitizeForLog(req.method),
      sanitizeForLog(req.path), route_template, res.status, req.body.size(), res.body.size(),
      seconds * 1e3);
}

}  // namespace heatgeo::server
