# Writes INPUT as a C++ raw string literal into OUTPUT (heatgeo::server::kOpenApiYaml).
file(READ ${INPUT} content)
set(delim "heatgeo_openapi_")
file(WRITE ${OUTPUT} "#include <string_view>\nnamespace heatgeo::server {\nextern const std::string_view kOpenApiYaml;\nconst std::string_view kOpenApiYaml = R\"${delim}(${content})${delim}\";\n}  // namespace heatgeo::server\n")
