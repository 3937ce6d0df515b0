// Helpers for the reader tests: hand-made inputs and error expectations.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "heatgeo/error.h"
#include "heatgeo/io.h"
#include "heatgeo/mesh.h"

namespace heatgeo::core::testing {

// Runs `read`, expecting an Error with `code` whose message contains `needle`.
template <typename F>
void expectError(F&& read, ErrorCode code, std::string_view needle) {
  try {
    read();
    ADD_FAILURE() << "no error thrown; expected " << errorCodeName(code) << " with '" << needle
                  << "'";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    EXPECT_NE(std::string_view(e.what()).find(needle), std::string_view::npos)
        << "message '" << e.what() << "' lacks '" << needle << "'";
  }
}

inline void expectReadError(std::string_view bytes, MeshFormat format, ErrorCode code,
                            std::string_view needle, const ReadLimits& limits = {}) {
  expectError([&] { readMesh(bytes, format, limits); }, code, needle);
}

// Little-endian / big-endian byte appenders for hand-built binary inputs.
template <typename T>
void put(std::string& out, T value, bool big = false) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  if (big)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  out.append(reinterpret_cast<const char*>(b), sizeof(T));
}

// The unit tetrahedron used across the tests: exactly representable in float.
inline Mesh tetrahedron() {
  Mesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

inline void expectSameMesh(const Mesh& got, const Mesh& want) {
  ASSERT_EQ(got.vertices.size(), want.vertices.size());
  ASSERT_EQ(got.faces.size(), want.faces.size());
  for (std::size_t i = 0; i < want.vertices.size(); ++i)
    for (int k = 0; k < 3; ++k)
      EXPECT_EQ(got.vertices[i][k], want.vertices[i][k]) << "vertex " << i;
  for (std::size_t i = 0; i < want.faces.size(); ++i)
    EXPECT_EQ(got.faces[i], want.faces[i]) << "face " << i;
}

}  // namespace heatgeo::core::testing
