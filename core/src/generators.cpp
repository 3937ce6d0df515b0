#include "heatgeo/generators.h"

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <unordered_map>

#include "heatgeo/error.h"

namespace heatgeo::core {
namespace {

std::uint64_t edgeKey(std::uint32_t a, std::uint32_t b) {
  if (a > b) std::swap(a, b);
  return (std::uint64_t{a} << 32) | b;
}

Vec3 midpoint(const Vec3& a, const Vec3& b) {
  return {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])};
}

// Triangulates the cells of an (nx+1) × (ny+1) vertex lattice (row-major),
// splitting each cell along the diagonal that `split_ac(i, j)` picks.
template <class SplitAc>
void triangulateLattice(Mesh& m, int nx, int ny, SplitAc split_ac) {
  auto id = [&](int i, int j) { return static_cast<std::uint32_t>(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const std::uint32_t a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if (split_ac(i, j)) {
        m.faces.push_back({a, b, c});
        m.faces.push_back({a, c, d});
      } else {
        m.faces.push_back({a, b, d});
        m.faces.push_back({b, c, d});
      }
    }
  }
}

void requirePositive(int value, const char* what) {
  if (value <= 0) throw Error(ErrorCode::kInvalidInput, std::string(what) + " must be positive");
}

}  // namespace

Mesh subdivide(const Mesh& mesh) {
  Mesh out;
  out.vertices = mesh.vertices;
  out.faces.reserve(mesh.faces.size() * 4);
  std::unordered_map<std::uint64_t, std::uint32_t> mid;
  mid.reserve(mesh.faces.size() * 2);
  auto midOf = [&](std::uint32_t a, std::uint32_t b) {
    auto [it, inserted] =
        mid.try_emplace(edgeKey(a, b), static_cast<std::uint32_t>(out.vertices.size()));
    if (inserted) out.vertices.push_back(midpoint(mesh.vertices[a], mesh.vertices[b]));
    return it->second;
  };
  for (const Triangle& t : mesh.faces) {
    const std::uint32_t ab = midOf(t[0], t[1]);
    const std::uint32_t bc = midOf(t[1], t[2]);
    const std::uint32_t ca = midOf(t[2], t[0]);
    out.faces.push_back({t[0], ab, ca});
    out.faces.push_back({t[1], bc, ab});
    out.faces.push_back({t[2], ca, bc});
    out.faces.push_back({ab, bc, ca});
  }
  return out;
}

Mesh icosphere(int level, double radius) {
  if (level < 0) throw Error(ErrorCode::kInvalidInput, "icosphere level must be >= 0");
  const double p = (1.0 + std::sqrt(5.0)) / 2.0;
  Mesh m;
  m.vertices = {{-1, p, 0},  {1, p, 0},  {-1, -p, 0}, {1, -p, 0}, {0, -1, p},  {0, 1, p},
                {0, -1, -p}, {0, 1, -p}, {p, 0, -1},  {p, 0, 1},  {-p, 0, -1}, {-p, 0, 1}};
  m.faces = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
             {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
             {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  auto project = [&](Mesh& mesh) {
    for (Vec3& v : mesh.vertices) {
      const double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      for (double& c : v) c *= radius / len;
    }
  };
  project(m);
  for (int i = 0; i < level; ++i) {
    m = subdivide(m);
    project(m);
  }
  return m;
}

Mesh grid(int nx, int ny, double width, double height) {
  requirePositive(nx, "grid nx");
  requirePositive(ny, "grid ny");
  Mesh m;
  m.vertices.reserve(static_cast<std::size_t>(nx + 1) * (ny + 1));
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) {
      m.vertices.push_back({width * i / nx, height * j / ny, 0.0});
    }
  }
  triangulateLattice(m, nx, ny, [](int i, int j) { return (i + j) % 2 == 0; });
  return m;
}

Mesh irregularSquare(int n, double size, double jitter, std::uint32_t seed) {
  requirePositive(n, "irregularSquare n");
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  std::bernoulli_distribution coin(0.5);
  Mesh m;
  const double h = size / n;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      double x = i * h, y = j * h;
      const bool bx = (i == 0 || i == n), by = (j == 0 || j == n);
      if (!bx) x += u(rng) * h;  // boundary vertices slide along their side only
      if (!by) y += u(rng) * h;
      m.vertices.push_back({x, y, 0.0});
    }
  }
  triangulateLattice(m, n, n, [&](int, int) { return coin(rng); });
  return m;
}

Mesh cylinder(int around, int along, double radius, double length) {
  if (around < 3)
    throw Error(ErrorCode::kInvalidInput, "cylinder needs at least 3 vertices around");
  requirePositive(along, "cylinder along");
  Mesh m;
  for (int j = 0; j <= along; ++j) {
    for (int i = 0; i < around; ++i) {
      const double a = 2.0 * std::numbers::pi * i / around;
      m.vertices.push_back({radius * std::cos(a), radius * std::sin(a), length * j / along});
    }
  }
  auto id = [&](int i, int j) { return static_cast<std::uint32_t>(j * around + (i % around)); };
  for (int j = 0; j < along; ++j) {
    for (int i = 0; i < around; ++i) {
      m.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return m;
}

Mesh disk(int rings, double radius) {
  requirePositive(rings, "disk rings");
  Mesh m;
  m.vertices.push_back({0, 0, 0});
  std::vector<std::uint32_t> ring_start{0};
  for (int r = 1; r <= rings; ++r) {
    ring_start.push_back(static_cast<std::uint32_t>(m.vertices.size()));
    const int count = 6 * r;
    for (int i = 0; i < count; ++i) {
      const double a = 2.0 * std::numbers::pi * i / count;
      m.vertices.push_back({radius * r / rings * std::cos(a), radius * r / rings * std::sin(a), 0});
    }
  }
  for (int i = 0; i < 6; ++i) m.faces.push_back({0, 1u + i, 1u + (i + 1) % 6});
  // Between ring r-1 (6(r-1) vertices) and ring r (6r): walk both by angle.
  for (int r = 2; r <= rings; ++r) {
    const int inner_n = 6 * (r - 1), outer_n = 6 * r;
    int i = 0, o = 0;
    while (i < inner_n || o < outer_n) {
      const std::uint32_t ci = ring_start[r - 1] + i % inner_n;
      const std::uint32_t ni = ring_start[r - 1] + (i + 1) % inner_n;
      const std::uint32_t co = ring_start[r] + o % outer_n;
      const std::uint32_t no = ring_start[r] + (o + 1) % outer_n;
      // Advance whichever ring's next vertex comes first in angle.
      const double next_inner = static_cast<double>(i + 1) / inner_n;
      const double next_outer = static_cast<double>(o + 1) / outer_n;
      if (o < outer_n && (i >= inner_n || next_outer <= next_inner)) {
        m.faces.push_back({ci, co, no});
        ++o;
      } else {
        m.faces.push_back({ci, co, ni});
        ++i;
      }
    }
  }
  return m;
}

Mesh torus(int major_segments, int minor_segments, double major_radius, double minor_radius) {
  if (major_segments < 3 || minor_segments < 3) {
    throw Error(ErrorCode::kInvalidInput, "torus needs at least 3 segments each way");
  }
  Mesh m;
  for (int i = 0; i < major_segments; ++i) {
    const double u = 2.0 * std::numbers::pi * i / major_segments;
    for (int j = 0; j < minor_segments; ++j) {
      const double v = 2.0 * std::numbers::pi * j / minor_segments;
      const double r = major_radius + minor_radius * std::cos(v);
      m.vertices.push_back({r * std::cos(u), r * std::sin(u), minor_radius * std::sin(v)});
    }
  }
  auto id = [&](int i, int j) {
    return static_cast<std::uint32_t>((i % major_segments) * minor_segments + (j % minor_segments));
  };
  for (int i = 0; i < major_segments; ++i) {
    for (int j = 0; j < minor_segments; ++j) {
      m.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return m;
}

Mesh concatenate(const Mesh& a, const Mesh& b) {
  Mesh m = a;
  const auto offset = static_cast<std::uint32_t>(a.vertices.size());
  m.vertices.insert(m.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (const Triangle& t : b.faces)
    m.faces.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  return m;
}

Mesh addSlivers(const Mesh& mesh, double fraction, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution pick(fraction);
  std::uniform_real_distribution<double> along(0.1, 0.9);
  std::uniform_real_distribution<double> off(1e-4, 1e-2);  // distance from the edge, in bary
  std::uniform_int_distribution<int> which(0, 2);
  Mesh m;
  m.vertices = mesh.vertices;
  m.faces.reserve(mesh.faces.size() * 2);
  for (const Triangle& t : mesh.faces) {
    if (!pick(rng)) {
      m.faces.push_back(t);
      continue;
    }
    // A new vertex just inside edge (t[k], t[k+1]): two needles and one sliver.
    const int k = which(rng);
    const std::uint32_t a = t[k], b = t[(k + 1) % 3], c = t[(k + 2) % 3];
    const double s = along(rng), e = off(rng);
    const Vec3& pa = mesh.vertices[a];
    const Vec3& pb = mesh.vertices[b];
    const Vec3& pc = mesh.vertices[c];
    Vec3 p;
    for (int d = 0; d < 3; ++d) p[d] = (1 - e) * ((1 - s) * pa[d] + s * pb[d]) + e * pc[d];
    const auto v = static_cast<std::uint32_t>(m.vertices.size());
    m.vertices.push_back(p);
    m.faces.push_back({a, b, v});
    m.faces.push_back({b, c, v});
    m.faces.push_back({c, a, v});
  }
  return m;
}

}  // namespace heatgeo::core
