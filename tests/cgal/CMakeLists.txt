# Accuracy against CGAL's exact geodesics and CGAL's own heat method.
if(HEATGEO_WITH_CGAL)
  include(${CMAKE_CURRENT_SOURCE_DIR}/oracle.cmake)
  heatgeo_add_test(test_cgal_accuracy
    SOURCES test_accuracy.cpp
    LIBS heatgeo_cgal_oracle
    TIMEOUT 300)
  heatgeo_add_test(test_cgal_soup
    SOURCES test_soup_accuracy.cpp test_cloud_accuracy.cpp
    LIBS heatgeo_cgal_oracle
    TIMEOUT 300)
endif()
# Exact geodesics against CGAL's exact method.
if(HEATGEO_WITH_CGAL)
  heatgeo_add_test(test_cgal_exact SOURCES test_exact.cpp LIBS heatgeo_cgal_oracle TIMEOUT 300)
endif()
# Geodesic path lengths against CGAL's exact distances.
if(HEATGEO_WITH_CGAL)
  heatgeo_add_test(test_cgal_paths
    SOURCES test_paths.cpp
    LIBS heatgeo_cgal_oracle
    TIMEOUT 300)
endif()
