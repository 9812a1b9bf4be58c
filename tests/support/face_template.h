#pragma once
// A 3000-vertex synthetic face template (mm), built once per test binary: a face-shaped, mirror
// symmetric surface with eye and mouth openings and no shared data needed. Header-only, so only
// the tests that use it link the synth module.

#include "facefit/mesh/mesh.h"
#include "facefit/synth/face_model.h"

namespace facefit::testing {

inline const Mesh& SmallFaceTemplate() {
  static const Mesh mesh = [] {
    TemplateOptions options;
    options.target_vertices = 3000;
    return MakeFaceTemplate(options, nullptr);
  }();
  return mesh;
}

}  // namespace facefit::testing
