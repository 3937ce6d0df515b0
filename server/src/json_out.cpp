#include "heatgeo/server/json_out.h"

#include <charconv>
#include <cmath>
#include <limits>

namespace heatgeo::server {

void appendNumber(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

void appendNumberArray(std::string& out, std::span<const double> values) {
  // Reserve generously once: at most 24 characters per double plus a comma.
  const std::size_t base = out.size();
  out.resize(base + 2 + values.size() * 25);
  char* p = out.data() + base;
  char* const end = out.data() + out.size();
  *p++ = '[';
  bool first = true;
  for (double v : values) {
    if (!first) *p++ = ',';
    first = false;
    if (std::isfinite(v)) {
      p = std::to_chars(p, end, v).ptr;
    } else {
      for (char ch : {'n', 'u', 'l', 'l'}) *p++ = ch;
    }
  }
  *p++ = ']';
  out.resize(static_cast<std::size_t>(p - out.data()));
}

void appendString(std::string& out, std::string_view s) {
  static constexpr char kHex[] = "0123456789abcdef";
  out.push_back('"');
  for (char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out.push_back('\\');
      out.push_back(ch);
    } else if (c < 0x20) {
      out += "\\u00";
      out.push_back(kHex[c >> 4]);
      out.push_back(kHex[c & 15]);
    } else {
      out.push_back(ch);
    }
  }
  out.push_back('"');
}

double maxFinite(std::span<const double> values) {
  double best = -std::numeric_limits<double>::infinity();
  bool any = false;
  for (double v : values) {
    if (std::isfinite(v) && v >= best) {
      best = v;
      any = true;
    }
  }
  return any ? best : std::numeric_limits<double>::quiet_NaN();
}

void appendSurfacePoint(std::string& out, std::uint32_t face, std::span<const double> bary,
                        std::span<const double> xyz) {
  out += "\"face\":";
  out += std::to_string(face);
  out += ",\"bary\":";
  appendNumberArray(out, bary);
  out += ",\"xyz\":";
  appendNumberArray(out, xyz);
}

}  // namespace heatgeo::server
