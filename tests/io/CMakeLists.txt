heatgeo_add_test(test_io
  SOURCES test_off_obj.cpp test_ply_stl_raw.cpp test_json.cpp test_sniff.cpp
          test_roundtrip.cpp test_report.cpp test_fuzz_regressions.cpp test_point_clouds.cpp)
