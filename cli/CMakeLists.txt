find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
add_executable(heatgeo main.cpp commands.cpp keygen.cpp progress.cpp path_command.cpp
               table_commands.cpp)
# OpenSSL: the CSPRNG and SHA-256 of `heatgeo keygen`.
target_link_libraries(heatgeo PRIVATE heatgeo_core heatgeo_process CLI11::CLI11 nlohmann_json::nlohmann_json
                                      OpenSSL::Crypto)
