#pragma once
// A blendshape rig as one glTF 2.0 binary (.glb), through tinygltf: the base mesh, one morph
// target per expression (position offsets, named in the mesh's extras.targetNames, the
// convention Blender and three.js read), the template's UVs when it has them, and a base colour
// texture (PNG inside the file) when one is given.
//
// glTF stores attributes per vertex, so a template with per-corner UVs (seams) is split into one
// glTF vertex per distinct (vertex, UV) pair; the custom attribute _TEMPLATE_VERTEX (float, exact
// below 2^24) keeps each one's template vertex index, so ReadRigGlb returns the rig in template
// order. Positions stay in the mesh's units; the node's scale turns them into glTF's metres.
// glTF's v runs down the image, OBJ's up: v is flipped on the way in and out.
#include <string>
#include <vector>

#include "facefit/io/image.h"
#include "facefit/mesh/mesh.h"

namespace facefit {

struct MorphRig {
  Mesh base;  // Positions and triangles; per-vertex or per-corner UVs optional.
  std::vector<std::string> target_names;
  std::vector<Points> targets;  // Absolute positions (#V by 3 each) of each expression.
  double metres_per_unit = 0.001;  // The node's scale: 0.001 for mm, 0.01 for cm, 1 for m.
  // Base colour through the UVs (e.g. the texture atlas), stored as PNG in the file; empty (or a
  // base without UVs): a plain skin colour.
  Image texture;
  // > 0: an animation "sequence" that shows target k alone from time k / animation_fps (step
  // interpolation of the morph weights), as a tracked sequence plays its frames; 0: none.
  double animation_fps = 0.0;
};

// Writes `rig` to `path` atomically. Throws InputError when it cannot be written; CHECKs that
// every target has the base's vertex count and names match targets.
void WriteRigGlb(const std::string& path, const MorphRig& rig);

// Reads a .glb written by WriteRigGlb (or any with one triangle primitive, morph targets and
// extras.targetNames; without _TEMPLATE_VERTEX every glTF vertex is a vertex). Throws InputError
// naming the file when it does not parse or lacks what a rig needs.
MorphRig ReadRigGlb(const std::string& path);

}  // namespace facefit
