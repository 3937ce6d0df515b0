// heatgeo-server: see README.md, "HTTP API".
#include <spdlog/spdlog.h>

#include <exception>

#include "heatgeo/process_init.h"
#include "heatgeo/server/config.h"
#include "heatgeo/server/http_server.h"

int main(int argc, char** argv) {
  heatgeo::core::initProcessThreading();
  int exit_code = 0;
  auto config = heatgeo::server::parseConfig(argc, argv, exit_code);
  if (!config) return exit_code;
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%eZ %l %v", spdlog::pattern_time_type::utc);
  spdlog::set_level(spdlog::level::from_str(config->log_level));
  try {
    return heatgeo::server::runServer(*config);
  } catch (const std::exception& e) {
    spdlog::critical("startup failed: {}", e.what());
    return 1;
  }
}
