// The field step: X = -∇u/|∇u| per face and its integrated divergence per
// vertex, fused in one pass over the faces, for one source set or several
// (docs/performance-solver.md#field-step).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "heat/field_kernels.h"
#include "parallel.h"
#include "tuning.h"

namespace heatgeo::core {

using detail::PooledMatrix;
using detail::resizeAdvised;
using heat::Column;
using heat::FaceCorners;
using heat::kUntrusted;
using Impl = HeatSolver::Impl;

void Impl::accumulateDivergence(const std::vector<const double*>& fields,
                                const std::vector<std::uint8_t>* stage, double* div,
                                std::size_t face_begin, std::size_t face_end) const {
  const std::vector<Triangle>& op_faces = operatorFaces();
  for (std::size_t f = face_begin; f < face_end; ++f) {
    const Triangle& t = op_faces[f];
    const double* uc = fields[0];
    if (stage) {
      const std::uint8_t s = std::max({(*stage)[t[0]], (*stage)[t[1]], (*stage)[t[2]]});
      if (s == kUntrusted) continue;
      uc = fields[s];
    }
    const FaceFrame& fg = face_gradient[f];
    const double u0 = uc[t[0]], u1 = uc[t[1]], u2 = uc[t[2]];
    const double gx = fg.gradX(u0, u1, u2);
    const double gy = fg.gradY(u0, u1, u2);
    double xx, xy;  // area-weighted X
    if (!heat::areaWeightedDirection(gx, gy, fg.area, xx, xy)) continue;
    div[t[0]] += -fg.gx1 * xx + fg.gy[0] * xy;
    div[t[1]] += fg.gx1 * xx + fg.gy[1] * xy;
    div[t[2]] += -0.0 * xx + fg.gy[2] * xy;
  }
}

namespace {

// The vertex-major work of one fused field step: kc values of u and of the
// divergence per vertex, and for far-field sets their stages and values in
// the next stage's field.
struct FusedLayout {
  std::optional<PooledMatrix> ut_buffer, dt_buffer, ut_next_buffer;
  const double* ut = nullptr;
  double* dt = nullptr;
  std::vector<std::uint8_t> stages;  // empty: every set is plain
  bool plain = true;
};

// A far-field set's column, its stages and fields.
struct FarColumn {
  std::size_t j;
  const std::uint8_t* stage;
  const double* const* fields;
  const std::ptrdiff_t* strides;
  std::size_t count;
};

// Vertices [v0, v1) into the layout: each vertex's kc values of u, a zeroed
// divergence, and for far-field sets their stage (0 for the others), and
// their values in their own stage's field and in the next one's.
void copyIn(FusedLayout& lay, const std::vector<const double*>& in, double* u_rows,
            const std::vector<FarColumn>& far_columns, Eigen::Index kc, Eigen::Index v0,
            Eigen::Index v1) {
  if (u_rows == nullptr) {
    double* ut_own = (*lay.ut_buffer)->data();
    for (Eigen::Index v = v0; v < v1; ++v) {
      double* to = ut_own + v * kc;
      for (Eigen::Index j = 0; j < kc; ++j) to[j] = in[static_cast<std::size_t>(j)][v];
    }
  }
  std::fill(lay.dt + v0 * kc, lay.dt + v1 * kc, 0.0);
  if (lay.plain) return;
  double* const ut_own = u_rows ? u_rows : (*lay.ut_buffer)->data();
  double* const next = (*lay.ut_next_buffer)->data();
  for (Eigen::Index v = v0; v < v1; ++v) {
    std::uint8_t* to = lay.stages.data() + v * kc;
    double* own = ut_own + v * kc;
    double* nx = next + v * kc;
    for (const FarColumn& fc : far_columns) {
      const std::uint8_t st = fc.stage[v];
      to[fc.j] = st;
      if (st == kUntrusted) {
        own[fc.j] = nx[fc.j] = 0.0;
        continue;
      }
      if (st != 0) own[fc.j] = fc.fields[st][v * fc.strides[st]];
      nx[fc.j] = st + 1u < fc.count ? fc.fields[st + 1u][v * fc.strides[st + 1u]] : 0.0;
    }
  }
}

}  // namespace

void Impl::runFaceRuns(std::size_t node, unsigned threads,
                       const std::function<void(std::size_t, std::size_t)>& range) const {
  const FaceRuns::Node& at = face_runs.nodes[node];
  if (threads < 2 || at.low < 0) {
    range(at.begin, at.end);
    return;
  }
  // The children side by side, the calling thread's with the larger share.
  detail::runParts(2, [&](std::size_t part, std::size_t) {
    if (part == 0) {
      runFaceRuns(static_cast<std::size_t>(at.low), threads - threads / 2, range);
    } else {
      runFaceRuns(static_cast<std::size_t>(at.high), threads / 2, range);
    }
  });
  range(at.straddle, at.end);
}

void Impl::accumulateDivergenceFused(Eigen::Ref<const Eigen::MatrixXd> u,
                                     std::span<const FieldColumn> cols,
                                     Eigen::Ref<Eigen::MatrixXd> div, unsigned threads,
                                     double* u_rows, double* div_rows) const {
  // Vertex-major copies (one column of ut per vertex): a face's three
  // corners then read and write contiguous runs of kc values, and the face
  // data is read once for all columns. The arithmetic per column is that of
  // accumulateDivergence, in the same order, so results are identical.
  const auto kc = static_cast<Eigen::Index>(cols.size());
  const auto n = static_cast<Eigen::Index>(num_operator_vertices);
  FusedLayout lay;
  if (u_rows == nullptr) lay.ut_buffer.emplace(kc, n);
  if (div_rows == nullptr) lay.dt_buffer.emplace(kc, n);
  lay.ut = u_rows ? u_rows : (*lay.ut_buffer)->data();
  lay.dt = div_rows ? div_rows : (*lay.dt_buffer)->data();
  // The copies in and out go vertex by vertex, all columns at once.
  std::vector<const double*> in(static_cast<std::size_t>(kc));
  std::vector<double*> out(static_cast<std::size_t>(kc));
  for (Eigen::Index j = 0; j < kc && u_rows == nullptr; ++j) {
    in[static_cast<std::size_t>(j)] = u.col(cols[static_cast<std::size_t>(j)].column).data();
  }
  for (Eigen::Index j = 0; j < kc && div_rows == nullptr; ++j) {
    out[static_cast<std::size_t>(j)] = div.col(cols[static_cast<std::size_t>(j)].column).data();
  }
  // With a face split the copies run on every thread of the budget, each on
  // its own vertices, and the faces' runs as many side by side as the
  // budget and the split allow (see FaceRuns).
  const bool split = threads >= 2 && face_runs.split();
  const std::size_t vertex_parts = split ? threads : 1;
  auto overVertices = [&](const auto& pass) {  // pass(v0, v1) over [0, n)
    detail::runParts(vertex_parts, [&](std::size_t part, std::size_t parts) {
      const auto [v0, v1] = detail::partOf(n, part, parts);
      pass(v0, v1);
    });
  };
  lay.plain = std::none_of(cols.begin(), cols.end(),
                           [](const FieldColumn& c) { return c.stage != nullptr; });
  if (!lay.plain) {
    resizeAdvised(lay.stages, static_cast<std::size_t>(n * kc));
    lay.ut_next_buffer.emplace(kc, n);
  }
  std::vector<FarColumn> far_columns;
  for (std::size_t j = 0; j < cols.size(); ++j) {
    if (cols[j].stage == nullptr) continue;
    far_columns.push_back({j, cols[j].stage->data(), cols[j].fields->data(),
                           cols[j].strides->data(), cols[j].fields->size()});
  }
  overVertices(
      [&](Eigen::Index v0, Eigen::Index v1) { copyIn(lay, in, u_rows, far_columns, kc, v0, v1); });
  const std::vector<Triangle>& op_faces = operatorFaces();
  const std::uint8_t* stages = lay.plain ? nullptr : lay.stages.data();
  auto faceRange = [&](std::size_t face_begin, std::size_t face_end) {
    if (heat::fieldAvx2Enabled() && kc >= 4) {
      heat::fieldsAvx2(op_faces, face_gradient.data(), face_begin, face_end, lay.ut, lay.dt,
                       static_cast<std::size_t>(kc), stages,
                       lay.plain ? nullptr : (*lay.ut_next_buffer)->data(), cols.data());
      return;
    }
    for (std::size_t f = face_begin; f < face_end; ++f) {
      const Triangle& t = op_faces[f];
      if (f + tuning::kFieldPrefetch < face_end) {
        heat::prefetchCorners(op_faces[f + tuning::kFieldPrefetch], lay.ut, lay.dt, stages, nullptr,
                              static_cast<std::size_t>(kc));
      }
      const FaceCorners fc(t, lay.ut, lay.dt, stages, static_cast<std::size_t>(kc));
      for (std::size_t j = 0; j < cols.size(); ++j) {
        heat::addFaceColumn(face_gradient[f], t, fc, cols[j], j);
      }
    }
  };
  if (split) {
    runFaceRuns(0, threads, faceRange);
  } else {
    faceRange(0, op_faces.size());
  }
  if (div_rows != nullptr) return;
  overVertices([&](Eigen::Index v0, Eigen::Index v1) {
    for (Eigen::Index v = v0; v < v1; ++v) {
      const double* from = lay.dt + v * kc;
      for (Eigen::Index j = 0; j < kc; ++j) out[static_cast<std::size_t>(j)][v] += from[j];
    }
  });
}

void Impl::fieldStep(Eigen::Ref<const Eigen::MatrixXd> u, std::span<const FieldColumn> cols,
                     Eigen::Ref<Eigen::MatrixXd> div, unsigned threads) const {
  const std::size_t nf = operatorFaces().size();
  // One column or several, all on this thread.
  auto fieldsOf = [&](std::span<const FieldColumn> some, unsigned fused_threads) {
    if (some.size() > 1) {
      accumulateDivergenceFused(u, some, div, fused_threads);
    } else if (some.size() == 1) {
      const std::vector<const double*> plain_fields{u.col(some[0].column).data()};
      accumulateDivergence(some[0].fields ? *some[0].fields : plain_fields, some[0].stage,
                           div.col(some[0].column).data(), 0, nf);
    }
  };
  const bool parallel = threads >= 2 && heat::partsFor(threads, num_operator_vertices) > 1;
  if (parallel && cols.size() == 1) {
    // The faces in blocks dealt out to the threads in turn: faces come in
    // about the order of their rows, and contiguous parts would give one
    // thread the sources' neighbourhood and another the far field, much of
    // it skipped. Each thread but the first sums into a buffer of its own
    // (faces share vertices), added in thread order.
    const std::vector<const double*> plain_fields{u.col(cols[0].column).data()};
    const auto& fields = cols[0].fields ? *cols[0].fields : plain_fields;
    const std::vector<std::uint8_t>* stage = cols[0].stage;
    const std::size_t parts = threads;
    std::vector<std::vector<double>> sums(parts - 1);
    double* const first = div.col(cols[0].column).data();
    detail::runParts(parts, [&](std::size_t part, std::size_t count) {
      double* out = first;
      if (part > 0) {
        sums[part - 1].assign(num_operator_vertices, 0.0);
        out = sums[part - 1].data();
      }
      for (std::size_t b = part * tuning::kFieldBlock; b < nf; b += count * tuning::kFieldBlock) {
        accumulateDivergence(fields, stage, out, b, std::min(nf, b + tuning::kFieldBlock));
      }
    });
    const auto n = static_cast<Eigen::Index>(num_operator_vertices);
    for (const std::vector<double>& sum : sums) {
      div.col(cols[0].column) += Eigen::Map<const Eigen::VectorXd>(sum.data(), n);
    }
  } else if (parallel && face_runs.split()) {
    // Every thread on every column, each on its own faces and rows.
    fieldsOf(cols, threads);
  } else if (parallel) {
    // The columns dealt out to the threads in turn: far-field sets, dearer
    // per face past their first field, are listed last and so shared out too.
    const std::size_t parts = std::min<std::size_t>(threads, cols.size());
    std::vector<std::vector<FieldColumn>> shares(parts);
    for (std::size_t j = 0; j < cols.size(); ++j) shares[j % parts].push_back(cols[j]);
    detail::runParts(parts, [&](std::size_t part, std::size_t) { fieldsOf(shares[part], 1); });
  } else {
    fieldsOf(cols, 1);
  }
}

}  // namespace heatgeo::core
