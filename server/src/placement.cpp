// The client half of upload placement (placement.h). With http_server.cpp,
// one of the two translation units that include httplib.h: this one only as
// a client, to the balancer.
#include "heatgeo/server/placement.h"

#include <httplib.h>

#include <cmath>

namespace heatgeo::server {

namespace {

class BalancerPlacement final : public Placement {
 public:
  BalancerPlacement(HttpEndpoint balancer, double timeout_s)
      : balancer_(std::move(balancer)), timeout_s_(timeout_s) {}

  RemotePrepare prepare(const std::string& id, const std::string& authorization) override {
    RemotePrepare out;
    // One client per call: httplib's Client is not meant for concurrent use,
    // and an upload is rare next to the preparation it waits for.
    httplib::Client client(balancer_.host, balancer_.port);
    client.set_connection_timeout(2, 0);
    const auto sec = static_cast<time_t>(std::floor(timeout_s_));
    client.set_read_timeout(sec,
                            static_cast<time_t>((timeout_s_ - static_cast<double>(sec)) * 1e6));
    client.set_write_timeout(5, 0);
    httplib::Headers headers;
    if (!authorization.empty()) headers.emplace("Authorization", authorization);
    auto res =
        client.Post("/v1/meshes/" + id + "/prepare", headers, std::string(), "application/json");
    if (!res) {
      out.detail = "no response from the balancer: " + httplib::to_string(res.error());
      return out;
    }
    out.status = res->status;
    out.body = nlohmann::json::parse(res->body, nullptr, /*allow_exceptions=*/false);
    const bool is_error_doc = out.body.is_object() && out.body.contains("error") &&
                              out.body["error"].is_object() &&
                              out.body["error"].value("code", "").size() > 0;
    const bool is_prepared_doc =
        out.body.is_object() && out.body.value("id", "") == id && out.body.contains("bytes_held") &&
        out.body["bytes_held"].is_number_unsigned() && out.body.contains("prepare_ms") &&
        out.body["prepare_ms"].is_number() &&
        (!out.body.contains("replica") || out.body["replica"].is_null() ||
         out.body["replica"].is_string());
    if (res->status == 200 && is_prepared_doc) {
      out.outcome = RemotePrepare::Outcome::kPrepared;
    } else if ((res->status == 413 || res->status == 422) && is_error_doc) {
      out.outcome = RemotePrepare::Outcome::kRefused;
    } else {
      out.detail = "the balancer answered " + std::to_string(res->status);
      if (is_error_doc) out.detail += " " + out.body["error"].value("code", "");
    }
    return out;
  }

 private:
  HttpEndpoint balancer_;
  double timeout_s_;
};

}  // namespace

std::unique_ptr<Placement> makeBalancerPlacement(const HttpEndpoint& balancer, double timeout_s) {
  return std::make_unique<BalancerPlacement>(balancer, timeout_s);
}

}  // namespace heatgeo::server
