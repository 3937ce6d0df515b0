// The process-wide threading set-up that heatgeo's programs choose for
// themselves, in one explicit call (library heatgeo_process).
//
// heatgeo_core never changes a global setting: it takes a thread budget per
// call and runs its own threads. What it links, though, brings threads of
// its own, and a program whose parallelism is the core's (the server, the
// CLI, the benchmarks, the tests) wants them off:
//   - BLAS: Debian's OpenBLAS starts its own threads inside each call that
//     CHOLMOD's supernodal kernels or our solves make; on top of our
//     threads they oversubscribe the cores. The call sets OpenBLAS to one
//     thread (openblas_set_num_threads, looked up at run time: the BLAS
//     behind libblas.so.3 is whichever the system's alternatives select)
//     and stops the pool it started when it loaded, whose idle threads
//     otherwise spin for a while after start-up.
//   - OpenMP: Debian's CHOLMOD opens parallel regions in its supernodal
//     factorization. The call sets the nesting depth to 0
//     (omp_set_max_active_levels), and from then on this library's
//     definition of GOMP_parallel, which the dynamic linker binds CHOLMOD's
//     calls to ahead of libgomp's, runs each region on the calling thread
//     without libgomp building and freeing a team for it. CHOLMOD's regions
//     are `parallel for` loops with the static schedule, so results are bit
//     for bit those of a team of one. Until the call, that definition
//     forwards to libgomp's (dlsym(RTLD_NEXT)): linking this library alone
//     changes nothing.
// A program that embeds heatgeo_core and skips the call gets correct
// results, perhaps slower (a factorization whose BLAS calls run on several
// threads may round differently, within round-off). Evidence:
// docs/performance-factor.md#process-init.
#pragma once

namespace heatgeo::core {

// Call first in main(), before any other thread starts and before any
// heatgeo work; later calls do nothing. No other code of the process should
// use OpenMP afterwards: its regions would run serially.
void initProcessThreading();

}  // namespace heatgeo::core
