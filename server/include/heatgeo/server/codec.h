// Byte-level encodings of responses: gzip, and distances as float32.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include "heatgeo/mesh.h"

namespace heatgeo::server {

// True when an Accept-Encoding header value admits gzip (q > 0).
bool acceptsGzip(std::string_view accept_encoding);

// gzip (RFC 1952) of `data` at the fastest level: responses are compressed on
// the request path, so speed matters more than ratio.
std::string gzipCompress(std::string_view data);

// Appends `values` as IEEE-754 float32, little-endian (+inf stays +inf).
void appendFloat32Le(std::string& out, std::span<const double> values);

// The mesh in the raw upload framing (docs/formats.md) with
// float32 positions: what a browser puts straight into typed arrays, and a
// valid upload body itself. Faces are the mesh's triangles in its own order,
// so face i here is face i of every surface point the API takes.
std::string encodeRawFloat32(const core::Mesh& mesh);

}  // namespace heatgeo::server
