// Administration endpoints: list, get, delete and prepare stored meshes, the
// mesh geometry for the viewer, and the service's own health, readiness,
// metrics and OpenAPI document.
#pragma once

#include <atomic>
#include <string>

#include "heatgeo/server/auth.h"
#include "heatgeo/server/http_types.h"
#include "heatgeo/server/service_context.h"

namespace heatgeo::server {

class AdminService {
 public:
  explicit AdminService(ServiceContext& ctx) : ctx_(ctx) {}

  // `who` is the authenticated client; its name is the namespace. `all`:
  // every client's meshes (the caller has checked the admin role).
  HttpResponse listMeshes(const Principal& who = Principal::local(), bool all = false);
  HttpResponse getMesh(const std::string& id, const Principal& who = Principal::local());
  HttpResponse deleteMesh(const std::string& id, const Principal& who = Principal::local());
  HttpResponse geometry(const std::string& id, const Principal& who = Principal::local());
  // Prepares (or finds prepared) the caller's mesh; never forwards.
  HttpResponse prepare(const std::string& id, Clock::time_point received,
                       const Principal& who = Principal::local());

  HttpResponse healthz() const;
  HttpResponse readyz() const;
  HttpResponse metricsText() const;
  static HttpResponse openapi();

  void setReady(bool ready) { ready_ = ready; }
  void setDraining() { draining_ = true; }

 private:
  ServiceContext& ctx_;
  std::atomic<bool> ready_{false};
  std::atomic<bool> draining_{false};
};

}  // namespace heatgeo::server
