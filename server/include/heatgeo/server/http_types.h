// Plain HTTP request and response structs: what handlers take and return, so
// they are testable without sockets. Only http_server.cpp converts them from
// and to cpp-httplib's types.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace heatgeo::server {

struct Principal;  // auth.h

struct HttpRequest {
  std::string method;
  std::string path;
  std::string request_id;
  std::string remote;                              // peer address, for logs
  std::map<std::string, std::string> path_params;  // e.g. {"id", "..."}
  std::multimap<std::string, std::string> query;
  std::map<std::string, std::string> headers;  // names lowercased
  std::string body;
  // Set by Service::admit when the caller was authenticated before its body
  // was read; null otherwise.
  std::shared_ptr<const Principal> principal;

  std::optional<std::string> header(const std::string& lower_name) const {
    auto it = headers.find(lower_name);
    if (it == headers.end()) return std::nullopt;
    return it->second;
  }
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  // A body produced piece by piece after the status and headers are sent
  // (chunked transfer), instead of `body`: it calls `sink` with each piece
  // and returns false to abort the response (the sink returns false once
  // the client is gone). Computed while it is sent, so it must own what it
  // reads.
  using Sink = std::function<bool(std::string_view)>;
  std::function<bool(const Sink& sink)> stream;

  void setHeader(std::string name, std::string value) {
    for (auto& [n, v] : headers) {
      if (n == name) {
        v = std::move(value);
        return;
      }
    }
    headers.emplace_back(std::move(name), std::move(value));
  }
  std::optional<std::string> header(const std::string& name) const {
    for (const auto& [n, v] : headers) {
      if (n == name) return v;
    }
    return std::nullopt;
  }
};

}  // namespace heatgeo::server
