heatgeo_add_test(test_core_operators SOURCES test_operators.cpp test_topology.cpp test_generators.cpp test_cholesky.cpp
                 test_glued_flips.cpp
                 test_work_pool.cpp NO_PROCESS_INIT)
# test_cholesky.cpp, test_glued_flips.cpp and test_work_pool.cpp hold internal
# pieces (the Cholesky wrapper, the flips' halfedges, the work-matrix pool) to
# account directly. Without the process set-up: the factors' results must not
# depend on it.
target_include_directories(test_core_operators PRIVATE ${CMAKE_SOURCE_DIR}/core/src)
heatgeo_add_test(test_core_heat SOURCES test_heat_solver.cpp test_locator.cpp test_heat_accuracy.cpp test_far_field.cpp test_intrinsic.cpp test_refine.cpp
                 test_prepare_progress.cpp test_tufted.cpp test_point_cloud.cpp
                 test_cloud_nearest.cpp test_distance_table.cpp)
# test_locator.cpp reads TBB's process-wide settings, to check that the
# locator leaves them alone.
find_package(TBB REQUIRED)
target_link_libraries(test_core_heat PRIVATE TBB::tbb)
heatgeo_add_test(test_core_exact SOURCES test_exact_geodesics.cpp)
# Every thread budget against one thread, on meshes where every parallel path runs.
heatgeo_add_test(test_core_threads SOURCES test_threads.cpp)
# The Cholesky tests again on the compact kernels' SSE2 baseline (they take
# AVX2 where the CPU has it; see core/src/cholesky/compact_kernels.h), but
# the schedules-by-widths sweep, whose splits do not depend on the kernels.
add_test(NAME CholeskyFactor.BaselineKernels
         COMMAND test_core_operators
                 --gtest_filter=CholeskyFactor.*:-CholeskyFactor.AnyScheduleAndCallWidthMatchTheSerialSolve)
set_tests_properties(CholeskyFactor.BaselineKernels PROPERTIES ENVIRONMENT HEATGEO_NO_AVX2=1
                                                               TIMEOUT 300 LABELS core)
# And the batches against single queries on the field step's scalar loop
# (batches take AVX2 there too, far-field sets included; see fieldsAvx2 in
# core/src/heat/field_avx2.cpp).
add_test(NAME HeatSolver.BaselineKernels
         COMMAND test_core_heat --gtest_filter=HeatSolver.Batch*:FarField.*MatchSingles)
set_tests_properties(HeatSolver.BaselineKernels PROPERTIES ENVIRONMENT HEATGEO_NO_AVX2=1 TIMEOUT 300
                                                          LABELS core)
# The CLI's --method exact on a flat grid (Euclidean distances).
if(TARGET heatgeo)
  add_test(NAME cli_distance_exact COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli_exact.py)
  set_tests_properties(cli_distance_exact PROPERTIES TIMEOUT 60 LABELS core
                       ENVIRONMENT "HEATGEO_CLI_BIN=$<TARGET_FILE:heatgeo>")
endif()
# Geodesic paths on analytic surfaces (heatgeo/geodesic_path.h).
heatgeo_add_test(test_core_paths SOURCES test_geodesic_path.cpp)
