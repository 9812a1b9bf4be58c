#include "facefit/mesh/mesh.h"

#include <glog/logging.h>

namespace facefit {

void Mesh::CheckConsistent() const {
  const int n = num_vertices();
  CHECK(normals.rows() == 0 || normals.rows() == n) << "normals: " << normals.rows() << " vs " << n;
  CHECK(colors.rows() == 0 || colors.rows() == n) << "colors: " << colors.rows() << " vs " << n;
  CHECK(pixels.rows() == 0 || pixels.rows() == n) << "pixels: " << pixels.rows() << " vs " << n;
  if (num_triangles() > 0) {
    CHECK_GE(triangles.minCoeff(), 0);
    CHECK_LT(triangles.maxCoeff(), n);
  }
  if (has_per_corner_uvs()) {
    CHECK_EQ(uv_triangles.rows(), triangles.rows());
    CHECK_GE(uv_triangles.minCoeff(), 0);
    CHECK_LT(uv_triangles.maxCoeff(), uvs.rows());
  } else {
    CHECK(uvs.rows() == 0 || uvs.rows() == n) << "per-vertex uvs: " << uvs.rows() << " vs " << n;
  }
}

}  // namespace facefit
