// SurfaceLocator on Embree 3: a BVH over the faces built once, searched by
// rtcPointQuery with an exact double-precision distance per candidate face
// (docs/nearest.md has the measurements behind the choice of library).
#include "heatgeo/surface_locator.h"

#include <embree3/rtcore.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <cmath>
#include <string>

#include "heatgeo/error.h"
#include "parallel.h"
#include "tuning.h"

namespace heatgeo::core {

struct SurfaceLocator::Impl {
  const Mesh* mesh = nullptr;
  Vec3 center{0, 0, 0};  // Embree's single-precision copy is relative to it
  double extent = 0;     // the largest coordinate of that copy, in magnitude
  // Embree's copies of the mesh, each padded by one element's last 4 bytes:
  // Embree reads a buffer's last element with a 16-byte load.
  std::vector<float> vertices;       // x, y, z a vertex, relative to `center`
  std::vector<std::uint32_t> faces;  // the mesh's faces
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::atomic<std::ptrdiff_t> embree_bytes{0};

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

namespace {

// Embree's allocations, counted for bytesHeld(); never refused.
bool countBytes(void* user, std::ptrdiff_t bytes, bool /*post*/) {
  static_cast<SurfaceLocator::Impl*>(user)->embree_bytes += bytes;
  return true;
}

void failIfError(RTCDevice device, const char* what) {
  const RTCError error = rtcGetDeviceError(device);
  if (error != RTC_ERROR_NONE) {
    throw Error(ErrorCode::kInternal,
                std::string("Embree failed at ") + what + " (error " + std::to_string(error) + ")");
  }
}

// The search state of one query, shared with the point-query callback.
struct Search {
  const Mesh* mesh;
  Vec3 query;     // in the caller's coordinates
  double margin;  // added to the best distance as the search radius
  double best_d2 = INFINITY;
  std::uint32_t best_face = 0;
  std::array<double, 3> best_bary{1, 0, 0};
};

// Called for each face whose bounds reach the current radius: the exact
// distance to it, and the radius shrunk to the best so far plus the margin.
bool visitFace(RTCPointQueryFunctionArguments* args) {
  auto* s = static_cast<Search*>(args->userPtr);
  const Triangle& f = s->mesh->faces[args->primID];
  const Vec3& a = s->mesh->vertices[f[0]];
  const Vec3& b = s->mesh->vertices[f[1]];
  const Vec3& c = s->mesh->vertices[f[2]];
  const std::array<double, 3> w = closestOnTriangle(s->query, a, b, c);
  double d2 = 0;
  for (int i = 0; i < 3; ++i) {
    const double x = w[0] * a[i] + w[1] * b[i] + w[2] * c[i] - s->query[i];
    d2 += x * x;
  }
  // Ties go to the lower face index, so that the answer does not depend on
  // the BVH's traversal order.
  if (d2 < s->best_d2 || (d2 == s->best_d2 && args->primID < s->best_face)) {
    s->best_d2 = d2;
    s->best_face = args->primID;
    s->best_bary = w;
    const auto radius = static_cast<float>(std::sqrt(d2) + s->margin);
    if (radius < args->query->radius) {
      args->query->radius = radius;
      return true;
    }
  }
  return false;
}

}  // namespace

SurfaceLocator::SurfaceLocator(const Mesh& mesh, unsigned threads)
    : impl_(std::make_unique<Impl>()) {
  Impl& im = *impl_;
  im.mesh = &mesh;
  const BoundingBox box = boundingBox(mesh);
  for (int i = 0; i < 3; ++i) im.center[i] = 0.5 * (box.min[i] + box.max[i]);
  im.vertices.resize(3 * mesh.vertices.size() + 1);
  im.faces.resize(3 * mesh.faces.size() + 1);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (int i = 0; i < 3; ++i) im.faces[3 * f + i] = mesh.faces[f][i];
  }
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    for (int i = 0; i < 3; ++i) {
      const double x = mesh.vertices[v][i] - im.center[i];
      im.vertices[3 * v + i] = static_cast<float>(x);
      im.extent = std::max(im.extent, std::abs(x));
    }
  }
  // No "threads=" in the configuration: with TBB it would set TBB's
  // process-wide global_control. The build runs in an arena of our own.
  im.device = rtcNewDevice("verbose=0");
  if (!im.device) throw Error(ErrorCode::kInternal, "Embree could not create a device");
  rtcSetDeviceMemoryMonitorFunction(im.device, countBytes, &im);
  im.scene = rtcNewScene(im.device);
  rtcSetSceneFlags(im.scene, RTC_SCENE_FLAG_COMPACT);
  rtcSetSceneBuildQuality(im.scene, RTC_BUILD_QUALITY_MEDIUM);
  RTCGeometry geometry = rtcNewGeometry(im.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                             im.vertices.data(), 0, 3 * sizeof(float), mesh.vertices.size());
  rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, im.faces.data(),
                             0, 3 * sizeof(std::uint32_t), mesh.faces.size());
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(im.scene, geometry);
  rtcReleaseGeometry(geometry);
  tbb::task_arena arena(static_cast<int>(detail::resolveThreads(threads)));
  arena.execute([&] { rtcCommitScene(im.scene); });
  failIfError(im.device, "building the BVH");
}

SurfaceLocator::~SurfaceLocator() = default;

ClosestPoint SurfaceLocator::closest(const Vec3& query) const {
  const Impl& im = *impl_;
  RTCPointQuery q;
  double scale = im.extent;
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(query[i]) || std::abs(query[i]) > kMaxCoordinate) {
      throw Error(ErrorCode::kInvalidInput,
                  "point coordinates must be finite numbers of magnitude at most 1e30");
    }
    scale = std::max(scale, std::abs(query[i] - im.center[i]));
  }
  q.x = static_cast<float>(query[0] - im.center[0]);
  q.y = static_cast<float>(query[1] - im.center[1]);
  q.z = static_cast<float>(query[2] - im.center[2]);
  q.time = 0;
  q.radius = INFINITY;
  Search search{im.mesh, query, tuning::kLocatorMargin * FLT_EPSILON * scale};
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(im.scene, &q, &context, visitFace, &search);
  ClosestPoint out;
  out.point.face = search.best_face;
  out.point.bary = search.best_bary;
  const Triangle& f = im.mesh->faces[search.best_face];
  const auto& w = search.best_bary;
  for (int i = 0; i < 3; ++i) {
    out.xyz[i] = w[0] * im.mesh->vertices[f[0]][i] + w[1] * im.mesh->vertices[f[1]][i] +
                 w[2] * im.mesh->vertices[f[2]][i];
  }
  out.distance = std::sqrt(search.best_d2);
  return out;
}

std::vector<ClosestPoint> SurfaceLocator::closest(std::span<const Vec3> queries,
                                                  unsigned threads) const {
  std::vector<ClosestPoint> out(queries.size());
  const std::size_t parts = std::min<std::size_t>(
      detail::resolveThreads(threads),
      (queries.size() + tuning::kLocatorPartMin - 1) / tuning::kLocatorPartMin);
  detail::runParts(std::max<std::size_t>(parts, 1), [&](std::size_t p, std::size_t count) {
    const auto [begin, end] = detail::partOf(queries.size(), p, count);
    for (std::size_t i = begin; i < end; ++i) out[i] = closest(queries[i]);
  });
  return out;
}

std::size_t SurfaceLocator::bytesHeld() const {
  const std::ptrdiff_t embree = impl_->embree_bytes.load();
  return sizeof(Impl) + impl_->vertices.size() * sizeof(float) +
         impl_->faces.size() * sizeof(std::uint32_t) +
         static_cast<std::size_t>(std::max<std::ptrdiff_t>(embree, 0));
}

}  // namespace heatgeo::core
