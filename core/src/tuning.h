// Every tuning constant of the core, in one place. Each has a one-line
// reason and names the docs page that holds its evidence. Algorithmic
// choices that change results (thresholds of trust, time-step factors)
// live here too when they were chosen by measurement.
#pragma once

#include <cstddef>

namespace heatgeo::core::tuning {

// ---------------------------------------------------------------------------
// Heat solver: prepare policy, queries, batches, far field, field step
// (evidence: docs/performance-solver.md)
// ---------------------------------------------------------------------------



// ---------------------------------------------------------------------------
// Cholesky factors: layout, compact storage, solve schedule
// (evidence: docs/performance-factor.md)
// ---------------------------------------------------------------------------



}  // namespace heatgeo::core::tuning
