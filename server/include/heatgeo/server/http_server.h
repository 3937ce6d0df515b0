// The HTTP front end: binds, serves Service over cpp-httplib until SIGTERM or
// SIGINT, then stops accepting, finishes requests in flight and returns 0.
#pragma once

#include "heatgeo/server/config.h"

namespace heatgeo::server {

// Blocks until shutdown. Returns the process exit code.
int runServer(const Config& config);

}  // namespace heatgeo::server
