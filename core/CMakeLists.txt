add_library(heatgeo_core
  src/error.cpp
  src/mesh.cpp
  src/topology.cpp
  src/generators.cpp
  src/operators.cpp
  src/cholmod_solver.cpp
  src/heat_solver.cpp
  # Readers and the validation report (issue 3):
)
target_include_directories(heatgeo_core PUBLIC include PRIVATE src)
target_link_libraries(heatgeo_core PUBLIC Eigen3::Eigen PRIVATE CHOLMOD::CHOLMOD Threads::Threads)
