// Fast JSON output for large numeric arrays: a 100k-vertex distance field is
// written with std::to_chars into one buffer (nlohmann's dump of a giant array
// costs several times more).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace heatgeo::server {

// Appends the shortest round-trip decimal of `v`, or `null` when not finite.
void appendNumber(std::string& out, double v);

// Appends [v0,v1,...] with `null` for non-finite values.
void appendNumberArray(std::string& out, std::span<const double> values);

// Appends a JSON string literal (quotes and escapes).
void appendString(std::string& out, std::string_view s);
// The members "face":f,"bary":[...],"xyz":[...] of a surface point (no
// braces), as /nearest and /path write each point.
void appendSurfacePoint(std::string& out, std::uint32_t face, std::span<const double> bary,
                        std::span<const double> xyz);

// The largest finite value, or NaN when there is none (written as null).
double maxFinite(std::span<const double> values);

}  // namespace heatgeo::server
