// distance and distanceBatch: source sets in chunks, chunks scheduled over
// the thread budget, and the read-out of φ into distances
// (docs/performance-solver.md#batches-and-chunks).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "heat/solver_impl.h"
#include "heatgeo/error.h"
#include "parallel.h"
#include "tuning.h"

namespace heatgeo::core {

using detail::PooledMatrix;
using detail::reserveAdvised;
using heat::Clock;
using heat::kInf;
using heat::msSince;
using tuning::kBatchChunk;
using Impl = HeatSolver::Impl;

namespace {

// A solved chunk's φ, in either layout: set c's value at row r.
struct ChunkPhi {
  const double* data;
  std::size_t chunk;   // sets in the chunk
  std::size_t n_rows;  // the operators' vertices
  bool by_rows;
  double at(std::size_t r, std::size_t c) const {
    return by_rows ? data[r * chunk + c] : data[c * n_rows + r];
  }
};

// Per set and component: the sum of φ at its sources there and their count.
// Each component is shifted so that its sources sit at 0 (the mean over its
// sources: with several, the heat method's φ is only approximately equal at
// all of them).
struct SourceShift {
  std::vector<std::vector<double>> shift;
  std::vector<std::vector<std::uint32_t>> count;

  SourceShift(const Impl& impl, std::span<const std::vector<Source>> sets, const ChunkPhi& phi) {
    const Components& comps = impl.components;
    shift.assign(sets.size(), std::vector<double>(comps.count, 0.0));
    count.assign(sets.size(), std::vector<std::uint32_t>(comps.count, 0u));
    for (std::size_t c = 0; c < sets.size(); ++c) {
      for (const Source& src : sets[c]) {
        std::uint32_t row;  // the source's (a point's first corner's), for its component
        double value;
        if (src.kind == Source::Kind::kVertex) {
          row = impl.rowOf(src.vertex);
          value = phi.at(row, c);
        } else {
          const Triangle& f = impl.input.faces[src.point.face];
          const auto& b = src.point.bary;
          const double sum = b[0] + b[1] + b[2];
          const std::uint32_t r0 = impl.rowOf(f[0]), r1 = impl.rowOf(f[1]), r2 = impl.rowOf(f[2]);
          row = r0;
          value = (b[0] * phi.at(r0, c) + b[1] * phi.at(r1, c) + b[2] * phi.at(r2, c)) / sum;
        }
        shift[c][comps.label[row]] += value;
        ++count[c][comps.label[row]];
      }
    }
  }

  // One distance: set c's φ at a vertex v of component `label`.
  double distance(std::size_t c, double phi_value, std::uint32_t label, std::size_t v) const {
    if (count[c][label] == 0) return kInf;
    const double value = phi_value - shift[c][label] / count[c][label];
    if (!std::isfinite(value)) {
      throw Error(ErrorCode::kSolverFailure, "non-finite distance at vertex " + std::to_string(v));
    }
    // Discretization error can leave values just below the sources' level.
    return std::max(value, 0.0);
  }
};

// The read-out of an interleaved φ, vertex by vertex: each reads its row of
// every set's φ (one cache line for eight sets) and writes each set's
// distances in order. On `parts` threads, each on its own vertices.
void readOutRows(const Impl& impl, const ChunkPhi& phi, const SourceShift& shift,
                 std::span<std::vector<double>> out, std::size_t parts) {
  const Components& comps = impl.components;
  const std::size_t chunk = phi.chunk, nv = impl.num_vertices;
  // Per component and set, the shift to subtract, and whether a source reached it.
  std::vector<double> offset(comps.count * chunk, 0.0);
  std::vector<char> reached(comps.count * chunk, 0);
  for (std::size_t label = 0; label < comps.count; ++label) {
    for (std::size_t c = 0; c < chunk; ++c) {
      if (shift.count[c][label] == 0) continue;
      offset[label * chunk + c] = shift.shift[c][label] / shift.count[c][label];
      reached[label * chunk + c] = 1;
    }
  }
  std::array<double*, kBatchChunk> d{};
  for (std::size_t c = 0; c < chunk; ++c) d[c] = out[c].data();
  std::vector<char> all_finite(parts, 1);
  detail::runParts(parts, [&](std::size_t part, std::size_t count) {
    const auto [v0, v1] = detail::partOf(nv, part, count);
    bool finite = true;
    for (std::size_t v = v0; v < v1; ++v) {
      // The rows are read at random: ask for the ones a few vertices on.
      if (v + tuning::kOutputPrefetch < v1) {
        const std::uint32_t ahead = impl.rank[v + tuning::kOutputPrefetch];
        __builtin_prefetch(phi.data + static_cast<std::size_t>(ahead) * chunk);
        __builtin_prefetch(comps.label.data() + ahead);
      }
      const std::uint32_t r = impl.rank[v];
      const std::size_t base = std::size_t{comps.label[r]} * chunk;
      const double* row = phi.data + static_cast<std::size_t>(r) * chunk;
      for (std::size_t c = 0; c < chunk; ++c) {
        const double value = row[c] - offset[base + c];
        finite &= !reached[base + c] || std::isfinite(value);
        // Discretization error can leave values just below the sources' level.
        d[c][v] = reached[base + c] ? std::max(value, 0.0) : kInf;
      }
    }
    all_finite[part] = finite;
  });
  if (std::all_of(all_finite.begin(), all_finite.end(), [](char f) { return f != 0; })) return;
  // Name the first non-finite vertex, as SourceShift::distance does.
  for (std::size_t v = 0; v < nv; ++v) {
    const std::uint32_t r = impl.rank[v];
    for (std::size_t c = 0; c < chunk; ++c) shift.distance(c, phi.at(r, c), comps.label[r], v);
  }
}

// The read-out of φ in columns: rows in order (φ and the labels read in
// sequence, the distances written at their vertices), the refinement's
// vertices skipped.
void readOutColumns(const Impl& impl, const ChunkPhi& phi, const SourceShift& shift,
                    std::span<std::vector<double>> out) {
  const int* order = impl.rank.empty() ? nullptr : impl.poisson->supernodalOrder();
  for (std::size_t c = 0; c < phi.chunk; ++c) {
    std::vector<double>& d = out[c];
    const double* col = phi.data + c * phi.n_rows;
    for (std::size_t r = 0; r < phi.n_rows; ++r) {
      const auto v = static_cast<std::size_t>(order ? order[r] : r);
      if (v >= impl.num_vertices) continue;
      d[v] = shift.distance(c, col[r], impl.components.label[r], v);
    }
  }
}

// A table's target: its corners (input vertices and operator rows) and
// weights; a vertex is one corner of weight 1.
struct TableTarget {
  std::array<std::uint32_t, 3> vertex{};
  std::array<std::uint32_t, 3> row{};
  std::array<double, 3> weight{1, 0, 0};
  double sum = 1;
};

// Where a chunk's distances go: every vertex of each set's field (`fields`),
// or the targets' values into the rows of a table (`table`, row-major).
struct ChunkSink {
  std::span<std::vector<double>> fields;
  std::span<const TableTarget> targets;
  double* table = nullptr;
};

// Each set's distances at the targets, as HeatSolver::evaluate mixes a
// point's corners (a zero weight skipped, an unreachable corner unreachable).
void readOutTargets(const Impl& impl, const ChunkPhi& phi, const SourceShift& shift,
                    std::span<const TableTarget> targets, double* rows) {
  for (std::size_t c = 0; c < phi.chunk; ++c) {
    double* out = rows + c * targets.size();
    for (std::size_t j = 0; j < targets.size(); ++j) {
      const TableTarget& t = targets[j];
      double value = 0;
      for (int i = 0; i < 3 && std::isfinite(value); ++i) {
        if (t.weight[i] == 0) continue;
        const std::uint32_t r = t.row[i];
        value += t.weight[i] * shift.distance(c, phi.at(r, c), impl.components.label[r], t.vertex[i]);
      }
      out[j] = std::isfinite(value) ? value / t.sum : kInf;
    }
  }
}

// Chunks first_chunk, first_chunk + stride, ... of `sets`, one after
// another on `threads`, into `out`; their times summed into `timing`.
void solveChunks(const Impl& impl, std::span<const std::vector<Source>> sets, const ChunkSink& sink,
                 std::size_t first_chunk, std::size_t stride, unsigned threads,
                 QueryTiming& timing) {
  std::optional<PooledMatrix> phi_buffer, phi_rows_buffer;
  for (std::size_t first = first_chunk * kBatchChunk; first < sets.size();
       first += stride * kBatchChunk) {
    const std::size_t chunk = std::min(kBatchChunk, sets.size() - first);
    const auto chunk_sets = sets.subspan(first, chunk);
    QueryTiming part;
    impl.solveBatch(chunk_sets, phi_buffer, phi_rows_buffer, part, threads);
    timing.heat_ms += part.heat_ms;
    timing.field_ms += part.field_ms;
    timing.poisson_ms += part.poisson_ms;
    timing.continuation_solves += part.continuation_solves;
    const bool by_rows = phi_rows_buffer.has_value();
    const ChunkPhi phi{by_rows ? (*phi_rows_buffer)->data() : (*phi_buffer)->data(), chunk,
                       impl.num_operator_vertices, by_rows};
    const SourceShift shift(impl, chunk_sets, phi);
    if (sink.table != nullptr) {
      readOutTargets(impl, phi, shift, sink.targets, sink.table + first * sink.targets.size());
      phi_buffer.reset();
      phi_rows_buffer.reset();
      continue;
    }
    // The distances are zeroed on every thread of the budget on large
    // meshes, its share of the sets each: the zeroing is their first touch.
    const std::size_t nv = impl.num_vertices;
    const std::size_t parts = heat::partsFor(threads, nv);
    const auto chunk_out = sink.fields.subspan(first, chunk);
    for (std::vector<double>& d : chunk_out) reserveAdvised(d, nv);
    detail::runParts(parts, [&](std::size_t p, std::size_t count) {
      for (std::size_t c = p; c < chunk; c += count) chunk_out[c].resize(nv);
    });
    if (by_rows) {
      readOutRows(impl, phi, shift, chunk_out, parts);
    } else {
      readOutColumns(impl, phi, shift, chunk_out);
    }
    phi_buffer.reset();  // back to the pool before the next chunk's heat step
    phi_rows_buffer.reset();
  }
}

// How many chunks run side by side, each on a thread (and its share of the
// budget) of its own: every chunk a runner of its own while the budget
// lasts, below kSideBySideMaxVertices (where their work matrices, held at
// once, still fit).
std::size_t chunkRunners(const Impl& impl, std::size_t sets, unsigned threads) {
  if (threads < 2 || sets <= kBatchChunk ||
      impl.num_operator_vertices >= tuning::kSideBySideMaxVertices) {
    return 1;
  }
  const std::size_t chunks = (sets + kBatchChunk - 1) / kBatchChunk;
  return std::min<std::size_t>(threads, chunks);
}

// The sets' chunks into `sink`: side by side, runner p taking chunks p,
// p + runners, ..., with threads / runners of the budget each (the first
// ones one more, if any is left over).
void runChunks(const Impl& impl, std::span<const std::vector<Source>> sets, const ChunkSink& sink,
               unsigned threads, Clock::time_point start, QueryTiming* timing) {
  const std::size_t runners = chunkRunners(impl, sets.size(), threads);
  std::vector<QueryTiming> timings(runners);
  detail::runParts(runners, [&](std::size_t p, std::size_t count) {
    const auto share = static_cast<unsigned>(threads / count + (p < threads % count ? 1 : 0));
    solveChunks(impl, sets, sink, p, count, share, timings[p]);
  });
  // Each runner's phases ran one after another: the longest runner's sums
  // are the wall time.
  QueryTiming local = timings[0];
  for (std::size_t p = 1; p < runners; ++p) {
    local.heat_ms = std::max(local.heat_ms, timings[p].heat_ms);
    local.field_ms = std::max(local.field_ms, timings[p].field_ms);
    local.poisson_ms = std::max(local.poisson_ms, timings[p].poisson_ms);
    local.continuation_solves += timings[p].continuation_solves;
  }
  local.total_ms = msSince(start);
  if (timing) *timing = local;
}

// The sets checked, with positions replaced by surface points (in
// `storage`, when any set has one): the chunks see no positions.
std::span<const std::vector<Source>> checkedSets(const HeatSolver& solver,
                                                 std::span<const std::vector<Source>> sets,
                                                 std::vector<std::vector<Source>>& storage) {
  for (const auto& set : sets) solver.checkSources(set);
  const auto hasPosition = [](const std::vector<Source>& set) {
    return std::any_of(set.begin(), set.end(),
                       [](const Source& s) { return s.kind == Source::Kind::kPosition; });
  };
  if (!std::any_of(sets.begin(), sets.end(), hasPosition)) return sets;
  storage.reserve(sets.size());
  for (const auto& set : sets) storage.push_back(solver.resolve(set));
  return storage;
}

}  // namespace

std::vector<std::vector<double>> HeatSolver::distanceBatch(
    std::span<const std::vector<Source>> sets, const QueryOptions& options,
    QueryTiming* timing) const {
  const auto start = Clock::now();
  const heat::FlushSubnormals flush;
  std::vector<std::vector<Source>> resolved;
  sets = checkedSets(*this, sets, resolved);
  std::vector<std::vector<double>> out(sets.size());
  if (sets.empty()) return out;
  const unsigned threads = options.threads != 0 ? options.threads : impl_->default_threads;
  runChunks(*impl_, sets, ChunkSink{out, {}, nullptr}, threads, start, timing);
  if (impl_->tiny) impl_->tiny->patchFields(impl_->input, sets, out);
  return out;
}

std::vector<double> HeatSolver::distanceTable(std::span<const std::vector<Source>> sets,
                                              std::span<const Source> targets,
                                              const QueryOptions& options,
                                              QueryTiming* timing) const {
  const auto start = Clock::now();
  const heat::FlushSubnormals flush;
  std::vector<std::vector<Source>> resolved;
  sets = checkedSets(*this, sets, resolved);
  if (targets.empty()) return {};
  std::vector<TableTarget> at(targets.size());
  const std::vector<Source> snapped = resolve(targets);
  for (std::size_t j = 0; j < snapped.size(); ++j) {
    const Source& t = snapped[j];
    if (t.kind == Source::Kind::kVertex) {
      at[j].vertex[0] = t.vertex;
    } else {
      at[j].vertex = impl_->input.faces[t.point.face];
      at[j].weight = t.point.bary;
      at[j].sum = t.point.bary[0] + t.point.bary[1] + t.point.bary[2];
    }
    for (int i = 0; i < 3; ++i) at[j].row[i] = impl_->rowOf(at[j].vertex[i]);
  }
  std::vector<double> table(sets.size() * targets.size());
  if (sets.empty() || targets.empty()) return table;
  const unsigned threads = options.threads != 0 ? options.threads : impl_->default_threads;
  runChunks(*impl_, sets, ChunkSink{{}, at, table.data()}, threads, start, timing);
  if (impl_->tiny) impl_->tiny->patchTable(impl_->input, sets, snapped, table.data());
  return table;
}

std::vector<std::vector<double>> HeatSolver::distanceBatch(
    std::span<const std::vector<Source>> sets, QueryTiming* timing) const {
  return distanceBatch(sets, QueryOptions{}, timing);
}

std::vector<double> HeatSolver::distance(std::span<const Source> sources,
                                         const QueryOptions& options, QueryTiming* timing) const {
  std::vector<std::vector<Source>> one(1, std::vector<Source>(sources.begin(), sources.end()));
  return std::move(distanceBatch(one, options, timing)[0]);
}

std::vector<double> HeatSolver::distance(std::span<const Source> sources,
                                         QueryTiming* timing) const {
  return distance(sources, QueryOptions{}, timing);
}

}  // namespace heatgeo::core
