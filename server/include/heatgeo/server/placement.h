// Where an upload is prepared when several replicas share one data directory
// behind a balancer that hashes the mesh ID in the URL (docs/deployment.md).
// An upload's ID is unknown until its body is read, so the balancer cannot
// route the upload itself to the mesh's owner. The replica that receives it
// stores the mesh and then asks the balancer for POST
// /v1/meshes/{id}/prepare: that URL carries the ID, so the balancer's hash
// delivers it to the owner, which prepares and keeps the solver. The upload
// is answered once that call returns, so the first query through the
// balancer finds the solver ready on its owner.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "heatgeo/server/config.h"

namespace heatgeo::server {

struct RemotePrepare {
  enum class Outcome {
    kPrepared,  // 200: the owner holds the solver; `body` is its PrepareResponse
    kRefused,   // a 4xx about the mesh itself (413, 422): `body` is the error document
    kFailed,    // no usable answer (unreachable, timeout, 5xx, malformed): prepare here
  };
  Outcome outcome = Outcome::kFailed;
  int status = 0;       // HTTP status, 0 when no response arrived
  nlohmann::json body;  // the parsed response (kPrepared, kRefused)
  std::string detail;   // why it failed, for the log
};

class Placement {
 public:
  virtual ~Placement() = default;
  // Asks the owner of `id` to prepare it, sending `authorization` (the
  // uploading client's Authorization header; empty: none). Never throws.
  virtual RemotePrepare prepare(const std::string& id, const std::string& authorization) = 0;
};

// The real client: cpp-httplib to `balancer`, connect timeout 2 s, the whole
// call bounded by `timeout_s`. Defined in http_server.cpp, the one file that
// includes httplib.h, and so only in the heatgeo-server executable.
std::unique_ptr<Placement> makeBalancerPlacement(const HttpEndpoint& balancer, double timeout_s);

}  // namespace heatgeo::server
