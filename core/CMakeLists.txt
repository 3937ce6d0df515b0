find_package(BLAS REQUIRED)  # the dense kernels of our supernodal solve
# The closest-point BVH (docs/nearest.md); TBB for the arena its build runs in.
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
add_library(heatgeo_core
  src/error.cpp
  src/mesh.cpp
  src/topology.cpp
  src/generators.cpp
  src/operators.cpp
  src/intrinsic.cpp
  src/tufted/tufted_cover.cpp
  src/tufted/glued_flips.cpp
  # nanoflann (header-only) stays private to the point-cloud files:
  src/pointcloud/local_triangulation.cpp
  src/pointcloud/surface_fit.cpp
  # The Cholesky wrapper (cholmod_solver.h), one file per part:
  src/cholesky/cholmod_util.cpp
  src/cholesky/ordering.cpp
  src/cholesky/permuted_pattern.cpp
  src/cholesky/symbolic.cpp
  src/cholesky/range_check.cpp
  src/cholesky/factor_layout.cpp
  src/cholesky/factor.cpp
  src/cholesky/compact_kernels.cpp
  src/cholesky/solve_schedule.cpp
  src/cholesky/supernodal_solve.cpp
  src/cholesky/simplicial_solve.cpp
  # The heat method (core/src/heat/solver_impl.h holds the prepared state):
  src/heat/prepare.cpp
  src/heat/face_order.cpp
  src/heat/face_merge.cpp
  src/heat/batch.cpp
  src/heat/far_field.cpp
  src/heat/field_step.cpp
  src/heat/field_avx2.cpp
  src/heat/query.cpp
  src/heat/sources.cpp
  src/heat/accuracy_check.cpp
  src/heat/tiny_components.cpp
  # Exact geodesics by window propagation (heatgeo/exact_geodesics.h):
  src/exact/prepare.cpp
  src/exact/propagate.cpp
  # Geodesic paths (heatgeo/geodesic_path.h):
  src/path/topology.cpp
  src/path/trace.cpp
  src/path/strip.cpp
  src/path/corridor.cpp
  src/path/geodesic_path.cpp
  # Closest surface points (heatgeo/surface_locator.h), on Embree:
  src/locate/surface_locator.cpp
  src/locate/closest_triangle.cpp
  src/pointcloud/point_index.cpp
  src/pointcloud/cloud_triangulation.cpp
  # Readers and the validation report:
  src/io.cpp
  src/io_off.cpp
  src/io_obj.cpp
  src/io_ply.cpp
  src/io_stl.cpp
  src/io_json.cpp  # nlohmann-json, header-only, private to this file
  src/io_raw.cpp
  src/io_xyz.cpp
  src/report.cpp
)
target_include_directories(heatgeo_core PUBLIC include PRIVATE src)
if(HEATGEO_PCH)
  target_precompile_headers(heatgeo_core PRIVATE <algorithm> <cmath> <cstdint> <string> <vector>
                            <Eigen/Core> <Eigen/SparseCore>)
endif()
target_link_libraries(heatgeo_core PUBLIC Eigen3::Eigen PRIVATE CHOLMOD::CHOLMOD METIS::METIS BLAS::BLAS Threads::Threads
                                    embree TBB::tbb)

# The process-wide threading set-up (heatgeo/process_init.h), apart from the
# core so that embedding heatgeo_core never changes process-wide state:
# programs link it and call initProcessThreading() first in main().
add_library(heatgeo_process src/process_init.cpp)
target_include_directories(heatgeo_process PUBLIC include)
target_link_libraries(heatgeo_process PRIVATE ${CMAKE_DL_LIBS})
