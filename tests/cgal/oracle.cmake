# The CGAL oracle library (exact geodesics, CGAL's heat method), shared by
# the accuracy tests and the benchmark: whichever comes first defines it.
# CGAL is GPL: this target is linked only by tests and benchmarks.
if(NOT TARGET heatgeo_cgal_oracle)
  add_library(heatgeo_cgal_oracle STATIC ${CMAKE_CURRENT_LIST_DIR}/exact_geodesics.cpp)
  target_include_directories(heatgeo_cgal_oracle PUBLIC ${CMAKE_CURRENT_LIST_DIR})
  # Only heatgeo's headers (Mesh, Source) are used: no link dependency on the core's sources.
  target_include_directories(heatgeo_cgal_oracle PUBLIC ${CMAKE_SOURCE_DIR}/core/include)
  target_link_libraries(heatgeo_cgal_oracle PRIVATE CGAL::CGAL Eigen3::Eigen)
  # Heat_method_3 needs CGAL's Eigen support switched on.
  target_compile_definitions(heatgeo_cgal_oracle PRIVATE CGAL_EIGEN3_ENABLED)
  # CGAL's own headers trip -Wshadow and friends; they are not ours to fix.
  target_compile_options(heatgeo_cgal_oracle PRIVATE -Wno-shadow -Wno-pedantic)
endif()
