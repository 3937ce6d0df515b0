// The one translation unit that includes CGAL (see exact_geodesics.h).
#include "exact_geodesics.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Heat_method_3/Surface_mesh_geodesic_distances_3.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_shortest_path.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace heatgeo::cgal_oracle {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
using VertexIndex = SurfaceMesh::Vertex_index;
using FaceIndex = SurfaceMesh::Face_index;
using ShortestPathTraits = CGAL::Surface_mesh_shortest_path_traits<Kernel, SurfaceMesh>;
using ShortestPath = CGAL::Surface_mesh_shortest_path<ShortestPathTraits>;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Same arrays, same order: CGAL's vertex i is heatgeo's vertex i and face f
// is face f (Surface_mesh hands out indices in insertion order and nothing is
// ever removed), so no index maps are needed.
SurfaceMesh toSurfaceMesh(const core::Mesh& mesh) {
  SurfaceMesh sm;
  sm.reserve(static_cast<SurfaceMesh::size_type>(mesh.numVertices()),
             static_cast<SurfaceMesh::size_type>(3 * mesh.numFaces() / 2 + 3),
             static_cast<SurfaceMesh::size_type>(mesh.numFaces()));
  for (const core::Vec3& p : mesh.vertices) sm.add_vertex(Point(p[0], p[1], p[2]));
  for (std::size_t f = 0; f < mesh.numFaces(); ++f) {
    const core::Triangle& t = mesh.faces[f];
    const FaceIndex added = sm.add_face(VertexIndex(t[0]), VertexIndex(t[1]), VertexIndex(t[2]));
    if (added == SurfaceMesh::null_face() || static_cast<std::size_t>(added.idx()) != f) {
      throw std::runtime_error("CGAL oracle: face " + std::to_string(f) +
                               " cannot be added to a CGAL::Surface_mesh (nonmanifold or "
                               "inconsistently oriented)");
    }
  }
  return sm;
}

// CGAL's Surface_mesh_geodesic_distances_3::summation_of_edges() and the
// time step of build(), reproduced for any of its graphs (the input mesh or
// the intrinsic Delaunay triangulation): every face adds half of each of its
// edges, a whole one on the border, so each undirected edge counts once.
template <typename Graph, typename PointMap>
double cgalStyleTimeStep(const Graph& g, const PointMap& vpm) {
  double edge_sum = 0;
  for (auto f : faces(g)) {
    const auto h1 = halfedge(f, g);
    const auto h2 = next(h1, g);
    const auto h3 = next(h2, g);
    const auto pj = get(vpm, target(h1, g));
    const auto pk = get(vpm, target(h2, g));
    const auto pi = get(vpm, target(h3, g));
    auto add = [&](auto h, const auto& a, const auto& b) {
      edge_sum += (CGAL::is_border(opposite(h, g), g) ? 1.0 : 0.5) *
                  std::sqrt(CGAL::to_double(CGAL::squared_distance(a, b)));
    };
    add(h1, pi, pj);
    add(h2, pj, pk);
    add(h3, pk, pi);
  }
  const double h = edge_sum / static_cast<double>(num_edges(g));
  return h * h;
}

}  // namespace

// ---------------------------------------------------------------------------
// Exact geodesics

struct ExactGeodesics::Impl {
  explicit Impl(const core::Mesh& m) : sm(toSurfaceMesh(m)), mesh(&m), paths(sm) {}
  SurfaceMesh sm;
  const core::Mesh* mesh;
  ShortestPath paths;  // holds a reference to sm: declared after it
};

ExactGeodesics::ExactGeodesics(const core::Mesh& mesh) : impl_(std::make_unique<Impl>(mesh)) {}
ExactGeodesics::~ExactGeodesics() = default;

std::vector<double> ExactGeodesics::distances(std::span<const core::Source> sources) {
  SurfaceMesh& sm = impl_->sm;
  ShortestPath& paths = impl_->paths;
  const ShortestPathTraits traits;
  const auto make_bary = traits.construct_barycentric_coordinates_object();
  paths.remove_all_source_points();
  for (const core::Source& s : sources) {
    if (s.kind == core::Source::Kind::kVertex) {
      if (s.vertex >= sm.number_of_vertices()) throw std::out_of_range("CGAL oracle: source vertex");
      paths.add_source_point(VertexIndex(s.vertex));
      continue;
    }
    if (s.point.face >= sm.number_of_faces()) throw std::out_of_range("CGAL oracle: source face");
    // CGAL's coordinate k belongs to source(next^k(halfedge(f))): find each
    // of those vertices among the heatgeo face's corners.
    const FaceIndex f(s.point.face);
    const core::Triangle& tri = impl_->mesh->faces[s.point.face];
    const double total = s.point.bary[0] + s.point.bary[1] + s.point.bary[2];
    double coords[3] = {0, 0, 0};
    auto h = sm.halfedge(f);
    for (int k = 0; k < 3; ++k, h = sm.next(h)) {
      const std::uint32_t v = sm.source(h).idx();
      const auto corner = std::find(tri.begin(), tri.end(), v) - tri.begin();
      coords[k] = s.point.bary[static_cast<std::size_t>(corner)] / total;
    }
    paths.add_source_point(f, make_bary(coords[0], coords[1], coords[2]));
  }
  paths.build_sequence_tree();
  std::vector<double> out(sm.number_of_vertices());
  for (VertexIndex v : sm.vertices()) {
    const double d = CGAL::to_double(paths.shortest_distance_to_source_points(v).first);
    out[v.idx()] = d < 0 ? kInf : d;  // CGAL: negative when no source is reachable
  }
  return out;
}

// ---------------------------------------------------------------------------
// CGAL's heat method

namespace {

using DirectHeat =
    CGAL::Heat_method_3::Surface_mesh_geodesic_distances_3<SurfaceMesh, CGAL::Heat_method_3::Direct>;
using IdtHeat = CGAL::Heat_method_3::Surface_mesh_geodesic_distances_3<
    SurfaceMesh, CGAL::Heat_method_3::Intrinsic_Delaunay>;

class HeatBase {
 public:
  virtual ~HeatBase() = default;
  virtual void run(std::span<const std::uint32_t> sources,
                   SurfaceMesh::Property_map<VertexIndex, double>& out) = 0;
  double time_step = 0;
};

template <typename Heat>
class HeatImpl final : public HeatBase {
 public:
  explicit HeatImpl(const SurfaceMesh& sm) : heat_(sm) {
    if constexpr (std::is_same_v<Heat, IdtHeat>) {
      // The intrinsic triangulation is a public base's member (Idt_storage):
      // CGAL computes its t on it, so reproduce that on the same object.
      time_step = cgalStyleTimeStep(heat_.m_idt, heat_.m_idt.vertex_point_map());
    } else {
      time_step = cgalStyleTimeStep(sm, sm.points());
    }
  }
  void run(std::span<const std::uint32_t> sources,
           SurfaceMesh::Property_map<VertexIndex, double>& out) override {
    heat_.clear_sources();
    for (std::uint32_t v : sources) heat_.add_source(VertexIndex(v));
    heat_.estimate_geodesic_distances(out);
  }

 private:
  Heat heat_;
};

}  // namespace

struct CgalHeatMethod::Impl {
  Impl(const core::Mesh& m, Mode md) : sm(toSurfaceMesh(m)), mode(md) {
    distance = sm.add_property_map<VertexIndex, double>("v:heatgeo_distance", 0.0).first;
    if (mode == Mode::kDirect) {
      heat = std::make_unique<HeatImpl<DirectHeat>>(sm);
    } else {
      heat = std::make_unique<HeatImpl<IdtHeat>>(sm);
    }
  }
  SurfaceMesh sm;
  Mode mode;
  SurfaceMesh::Property_map<VertexIndex, double> distance;
  std::unique_ptr<HeatBase> heat;  // refers to sm: declared after it
};

CgalHeatMethod::CgalHeatMethod(const core::Mesh& mesh, Mode mode)
    : impl_(std::make_unique<Impl>(mesh, mode)) {}
CgalHeatMethod::~CgalHeatMethod() = default;

std::vector<double> CgalHeatMethod::distances(std::span<const std::uint32_t> sources) {
  for (std::uint32_t v : sources) {
    if (v >= impl_->sm.number_of_vertices()) throw std::out_of_range("CGAL heat: source vertex");
  }
  impl_->heat->run(sources, impl_->distance);
  std::vector<double> out(impl_->sm.number_of_vertices());
  for (VertexIndex v : impl_->sm.vertices()) out[v.idx()] = impl_->distance[v];
  return out;
}

double CgalHeatMethod::timeStep() const { return impl_->heat->time_step; }
CgalHeatMethod::Mode CgalHeatMethod::mode() const { return impl_->mode; }

// ---------------------------------------------------------------------------

double cgalDirectTimeStep(const core::Mesh& mesh) {
  // Each undirected edge once, as CGAL counts it; done on the arrays so that
  // no CGAL mesh is needed (the value equals CgalHeatMethod::timeStep()).
  std::unordered_map<std::uint64_t, double> edges;
  edges.reserve(3 * mesh.numFaces() / 2 + 3);
  for (const core::Triangle& t : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      std::uint32_t a = t[k];
      std::uint32_t b = t[(k + 1) % 3];
      if (a > b) std::swap(a, b);
      const core::Vec3& p = mesh.vertices[a];
      const core::Vec3& q = mesh.vertices[b];
      const double len = std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                                   (p[2] - q[2]) * (p[2] - q[2]));
      edges.emplace((std::uint64_t{a} << 32) | b, len);
    }
  }
  double sum = 0;
  for (const auto& e : edges) sum += e.second;
  const double h = sum / static_cast<double>(edges.size());
  return h * h;
}

ErrorStats compareDistances(std::span<const double> approx, std::span<const double> exact) {
  if (approx.size() != exact.size()) throw std::invalid_argument("compareDistances: sizes differ");
  ErrorStats s;
  double sum_rel = 0;
  double sum_abs = 0;
  double sum_exact = 0;
  for (std::size_t i = 0; i < exact.size(); ++i) {
    const double a = approx[i];
    const double e = exact[i];
    if (std::isnan(a)) ++s.nan;
    if (std::isinf(e) || std::isinf(a) || std::isnan(a)) {
      if (!(std::isinf(e) && std::isinf(a) && a > 0)) ++s.mismatched_infinite;
      continue;
    }
    if (!(e > 0)) continue;
    const double err = std::abs(a - e);
    sum_rel += err / e;
    sum_abs += err;
    sum_exact += e;
    s.max_relative = std::max(s.max_relative, err / e);
    s.max_abs = std::max(s.max_abs, err);
    ++s.compared;
  }
  if (s.compared > 0) {
    s.mean_relative = sum_rel / static_cast<double>(s.compared);
    s.l1_relative = sum_abs / sum_exact;
  }
  return s;
}

}  // namespace heatgeo::cgal_oracle
