#include "heatgeo/server/mesh_id.h"

#include <openssl/evp.h>

#include <bit>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "heatgeo/error.h"

namespace heatgeo::server {

namespace {
constexpr std::string_view kMagic = "HGMESH01";

template <class T>
void put(std::string& out, T value) {
  static_assert(std::endian::native == std::endian::little, "little-endian hosts only");
  char buf[sizeof(T)];
  std::memcpy(buf, &value, sizeof(T));
  out.append(buf, sizeof(T));
}

template <class T>
T get(std::string_view bytes, std::size_t& pos) {
  T value;
  std::memcpy(&value, bytes.data() + pos, sizeof(T));
  pos += sizeof(T);
  return value;
}
}  // namespace

core::PrepareOptions MeshOptions::prepareOptions() const {
  core::PrepareOptions p;
  p.time_factor = time_factor;
  p.boundary = boundary;
  p.laplacian = laplacian;
  return p;
}

std::string_view laplacianName(core::LaplacianKind k) {
  switch (k) {
    case core::LaplacianKind::kCotan:
      return "cotan";
    case core::LaplacianKind::kIntrinsicDelaunay:
      return "intrinsic_delaunay";
    case core::LaplacianKind::kIntrinsicDelaunayRefined:
      return "intrinsic_delaunay_refined";
    case core::LaplacianKind::kAuto:
      return "auto";
    case core::LaplacianKind::kTufted:
      return "tufted";
  }
  return "intrinsic_delaunay";
}

bool parseLaplacian(std::string_view name, core::LaplacianKind& out) {
  for (auto k : {core::LaplacianKind::kCotan, core::LaplacianKind::kIntrinsicDelaunay,
                 core::LaplacianKind::kIntrinsicDelaunayRefined, core::LaplacianKind::kAuto,
                 core::LaplacianKind::kTufted}) {
    if (name == laplacianName(k)) {
      out = k;
      return true;
    }
  }
  return false;
}

std::string_view boundaryName(core::BoundaryCondition b) {
  switch (b) {
    case core::BoundaryCondition::kNeumann:
      return "neumann";
    case core::BoundaryCondition::kDirichlet:
      return "dirichlet";
    case core::BoundaryCondition::kAverage:
      return "average";
  }
  return "average";
}

bool parseBoundary(std::string_view name, core::BoundaryCondition& out) {
  for (auto b : {core::BoundaryCondition::kNeumann, core::BoundaryCondition::kDirichlet,
                 core::BoundaryCondition::kAverage}) {
    if (name == boundaryName(b)) {
      out = b;
      return true;
    }
  }
  return false;
}

std::string canonicalMeshBytes(const core::Mesh& mesh) {
  std::string out;
  out.reserve(kMagic.size() + 16 + mesh.vertices.size() * 24 + mesh.faces.size() * 12);
  out.append(kMagic);
  put<std::uint64_t>(out, mesh.vertices.size());
  put<std::uint64_t>(out, mesh.faces.size());
  for (const auto& v : mesh.vertices) {
    for (double x : v) put<double>(out, x == 0.0 ? 0.0 : x);
  }
  for (const auto& f : mesh.faces) {
    for (std::uint32_t i : f) put<std::uint32_t>(out, i);
  }
  return out;
}

core::Mesh meshFromCanonicalBytes(std::string_view bytes) {
  auto fail = [](const std::string& why) {
    throw core::Error(core::ErrorCode::kIo, "stored mesh is corrupt: " + why);
  };
  if (bytes.size() < kMagic.size() + 16 || bytes.substr(0, kMagic.size()) != kMagic) {
    fail("bad header");
  }
  std::size_t pos = kMagic.size();
  const auto nv = get<std::uint64_t>(bytes, pos);
  const auto nf = get<std::uint64_t>(bytes, pos);
  const std::uint64_t rest = bytes.size() - pos;
  if (nv > rest / 24 || nf > rest / 12 || nv * 24 + nf * 12 != rest) fail("size mismatch");
  core::Mesh mesh;
  mesh.vertices.resize(nv);
  mesh.faces.resize(nf);
  // A point cloud has no faces: an empty vector's data() may be null, which
  // memcpy must not be given even for zero bytes.
  if (nv != 0) std::memcpy(mesh.vertices.data(), bytes.data() + pos, nv * 24);
  if (nf != 0) std::memcpy(mesh.faces.data(), bytes.data() + pos + nv * 24, nf * 12);
  return mesh;
}

std::string meshId(std::string_view canonical_bytes, const MeshOptions& options) {
  char tf[64];
  const auto res = std::to_chars(tf, tf + sizeof tf, options.time_factor);
  std::string suffix = "\noptions:time_factor=";
  suffix.append(tf, res.ptr);
  suffix += ";boundary=";
  suffix += boundaryName(options.boundary);
  suffix += ";laplacian=";
  suffix += laplacianName(options.laplacian);

  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  if (ctx == nullptr || EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) != 1 ||
      EVP_DigestUpdate(ctx, canonical_bytes.data(), canonical_bytes.size()) != 1 ||
      EVP_DigestUpdate(ctx, suffix.data(), suffix.size()) != 1 ||
      EVP_DigestFinal_ex(ctx, digest, &len) != 1) {
    EVP_MD_CTX_free(ctx);
    throw std::runtime_error("SHA-256 failed");
  }
  EVP_MD_CTX_free(ctx);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(2 * len);
  for (unsigned i = 0; i < len; ++i) {
    hex.push_back(kHex[digest[i] >> 4]);
    hex.push_back(kHex[digest[i] & 15]);
  }
  return hex;
}

bool isValidMeshId(std::string_view id) {
  if (id.size() != 64) return false;
  for (char ch : id) {
    if (!((ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'f'))) return false;
  }
  return true;
}

}  // namespace heatgeo::server
