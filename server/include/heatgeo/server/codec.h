// Byte-level encodings of responses: gzip, and distances as float32.
#pragma once

#include <span>
#include <string>
#include <string_view>

namespace heatgeo::server {

// True when an Accept-Encoding header value admits gzip (q > 0).
bool acceptsGzip(std::string_view accept_encoding);

// gzip (RFC 1952) of `data` at the fastest level: responses are compressed on
// the request path, so speed matters more than ratio.
std::string gzipCompress(std::string_view data);

// Appends `values` as IEEE-754 float32, little-endian (+inf stays +inf).
void appendFloat32Le(std::string& out, std::span<const double> values);

}  // namespace heatgeo::server
