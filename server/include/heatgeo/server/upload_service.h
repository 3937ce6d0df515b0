// POST /v1/meshes: reads, validates, stores and prepares an uploaded mesh in
// the client's namespace; behind a balancer, asks the mesh's owner replica
// to prepare it (docs/deployment.md). With Prefer: respond-async (and no
// balancer) it answers 202 once the mesh is read and stored, and prepares
// it in the background (docs/clients.md#asynchronous-uploads).
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "heatgeo/server/auth.h"
#include "heatgeo/server/http_types.h"
#include "heatgeo/server/requests.h"
#include "heatgeo/server/service_context.h"

namespace heatgeo::server {

class UploadService {
 public:
  explicit UploadService(ServiceContext& ctx) : ctx_(ctx) {}

  // `who` is the authenticated client; its name is the namespace.
  HttpResponse handle(const UploadRequest& req, const Principal& who = Principal::local());

 private:
  // Reading the mesh file, on a prepare pool thread: the mesh and its report.
  struct Parsed;
  Parsed parse(const UploadRequest& req, const Principal& who, Clock::time_point deadline);
  // Reads and stores the mesh, answers 202 and leaves the preparation to a
  // background job, which takes over `who`'s prepare slot (entered by handle()).
  HttpResponse handleAsync(const UploadRequest& req, const Principal& who,
                           Clock::time_point deadline);
  // Throws DomainError kQuotaExceeded when storing `stored_bytes` more would
  // take `who` over its mesh or byte limit.
  void admitStored(const Principal& who, std::uint64_t stored_bytes);
  // Asks the mesh's owner to prepare a stored upload, or prepares it here
  // when that call fails.
  HttpResponse placeUpload(const NamespacedUpload& out, const Principal& who,
                           const std::string& authorization, Clock::time_point start);
  HttpResponse uploadResponse(const NamespacedUpload& out, std::size_t bytes_held,
                              double prepare_ms, std::string_view placement,
                              const nlohmann::json& prepared_by,
                              const nlohmann::json& accuracy) const;

  ServiceContext& ctx_;
};

}  // namespace heatgeo::server
