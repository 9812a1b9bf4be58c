#pragma once
// Synthetic face templates and models (mm), built once per test binary: face-shaped, mirror
// symmetric surfaces with eye and mouth openings and no shared data needed. Header-only, so only
// the tests that use them link the synth module.

#include "facefit/mesh/mesh.h"
#include "facefit/synth/face_model.h"

namespace facefit::testing {

// The synthetic face model (template, identity and expression modes) of about kVertices
// vertices, built once per test binary and vertex count (a fraction of a second each).
template <int kVertices>
const FaceModel& FaceModelOf() {
  static const FaceModel model([] {
    TemplateOptions options;
    options.target_vertices = kVertices;
    return options;
  }());
  return model;
}

inline const Mesh& SmallFaceTemplate() {
  static const Mesh mesh = [] {
    TemplateOptions options;
    options.target_vertices = 3000;
    return MakeFaceTemplate(options, nullptr);
  }();
  return mesh;
}

}  // namespace facefit::testing
