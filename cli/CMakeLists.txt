find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
add_executable(heatgeo main.cpp commands.cpp)
target_link_libraries(heatgeo PRIVATE heatgeo_core CLI11::CLI11 nlohmann_json::nlohmann_json)
