#include "heatgeo/server/codec.h"

#include <zlib.h>

#include <bit>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <stdexcept>

namespace heatgeo::server {

bool acceptsGzip(std::string_view header) {
  std::size_t start = 0;
  while (start < header.size()) {
    std::size_t end = header.find(',', start);
    if (end == std::string_view::npos) end = header.size();
    std::string_view item = header.substr(start, end - start);
    start = end + 1;
    std::string lower;
    for (char ch : item) {
      if (ch != ' ' && ch != '\t') lower.push_back(static_cast<char>(std::tolower(ch)));
    }
    const auto semi = lower.find(';');
    const std::string coding = lower.substr(0, semi);
    if (coding != "gzip" && coding != "*") continue;
    if (semi == std::string::npos) return true;
    const auto q = lower.find("q=", semi);
    if (q == std::string::npos) return true;
    try {
      if (std::stod(lower.substr(q + 2)) > 0) return true;
    } catch (const std::exception&) {
      // A malformed q-value: ignore this entry.
    }
  }
  return false;
}

std::string gzipCompress(std::string_view data) {
  z_stream zs{};
  if (deflateInit2(&zs, Z_BEST_SPEED, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
    throw std::runtime_error("deflateInit2 failed");
  }
  std::string out;
  out.resize(deflateBound(&zs, static_cast<uLong>(data.size())));
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = static_cast<uInt>(data.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&zs, Z_FINISH);
  const auto written = zs.total_out;
  deflateEnd(&zs);
  if (rc != Z_STREAM_END) throw std::runtime_error("deflate did not finish");
  out.resize(written);
  return out;
}

void appendFloat32Le(std::string& out, std::span<const double> values) {
  const std::size_t base = out.size();
  out.resize(base + 4 * values.size());
  char* p = out.data() + base;
  for (double v : values) {
    auto bits = std::bit_cast<std::uint32_t>(static_cast<float>(v));
    if constexpr (std::endian::native == std::endian::big) bits = __builtin_bswap32(bits);
    std::memcpy(p, &bits, 4);
    p += 4;
  }
}

namespace {
void appendU32Le(char*& p, std::uint32_t v) {
  if constexpr (std::endian::native == std::endian::big) v = __builtin_bswap32(v);
  std::memcpy(p, &v, 4);
  p += 4;
}
}  // namespace

std::string encodeRawFloat32(const core::Mesh& mesh) {
  const std::size_t nv = mesh.numVertices();
  const std::size_t nf = mesh.numFaces();
  std::string out(24 + 12 * nv + 12 * nf, '\0');
  char* p = out.data();
  std::memcpy(p, "HGEO", 4);
  p += 4;
  appendU32Le(p, 1);  // version
  appendU32Le(p, 1);  // float32 positions
  appendU32Le(p, 1);  // uint32 indices
  appendU32Le(p, static_cast<std::uint32_t>(nv));
  appendU32Le(p, static_cast<std::uint32_t>(nf));
  for (const auto& v : mesh.vertices) {
    for (double x : v) appendU32Le(p, std::bit_cast<std::uint32_t>(static_cast<float>(x)));
  }
  for (const auto& f : mesh.faces) {
    for (std::uint32_t i : f) appendU32Le(p, i);
  }
  return out;
}

}  // namespace heatgeo::server
