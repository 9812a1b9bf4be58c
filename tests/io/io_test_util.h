#pragma once
// Helpers shared by the io tests: writing fixture files, exact mesh comparison, and
// EXPECT_INPUT_ERROR (support/expect_input_error.h).

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "facefit/mesh/mesh.h"
#include "facefit/util/errors.h"
#include "support/expect_input_error.h"

namespace facefit::testing {

inline void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// Exact equality of every attribute (round trips must be the identity, not approximately).
inline void ExpectSameMesh(const Mesh& a, const Mesh& b) {
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.colors, b.colors);
  EXPECT_EQ(a.uvs, b.uvs);
  EXPECT_EQ(a.uv_triangles, b.uv_triangles);
  EXPECT_EQ(a.pixels, b.pixels);
}

}  // namespace facefit::testing
