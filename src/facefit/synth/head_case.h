#pragma once
// Scans of whole heads of other people, with exact ground truth for a face template that is a
// vertex prefix of the head (test data, not part of any fit): a head model in the layout of the
// shared data's ict-head folder (a neutral head mesh, identity modes and expression shapes as
// float32 vertex offsets, all in the neutral's topology and units), a random person made from it
// (identity coefficients, an anisotropic scale, maybe expressions), turned by yaw, pitch and roll
// before the virtual scanner (synth_case.h) with holes, noise and a random unit.
//
// The head carries its own scalp, ears and neck, so the scanner adds none; what the scan sees
// beyond the face is real head geometry joined to it, the case that breaks aligners which
// assume extra geometry is separate from the face. The truth for the template is the head's
// first #template vertices; "the true pose" is the least-squares similarity from the template's
// vertices to them (an anisotropic face has no exact similarity), for the caller to compute.

#include <cstdint>
#include <string>
#include <vector>

#include "facefit/mesh/mesh.h"
#include "facefit/synth/synth_case.h"

namespace facefit {

struct HeadModel {
  Mesh neutral;  // #V vertices; units and frame of the folder (ict-head: cm, +y up, +z forward).
  // Offsets of the neutral's vertices: identity_modes[k] and expressions[k] are #V by 3.
  std::vector<Points> identity_modes;
  std::vector<Points> expressions;
  std::vector<std::string> expression_names;  // One per expression.
};

// Reads `dir`/head_neutral.obj, identity_modes_*.f32 (the first file of that pattern, in name
// order), expression_deltas.f32 and expression_names.txt. Throws InputError naming the file
// when one is missing or its size is not a whole number of #V x 3 float32 blocks.
HeadModel ReadHeadModel(const std::string& dir);

struct HeadCaseOptions {
  // Unit of the head model's coordinates: "mm", "cm" or "m". Default "cm" (ict-head).
  std::string model_unit = "cm";
  // Standard deviation of each identity coefficient. Default 1.5 (the data README: faces that
  // behave like real people's under fitting). >= 0.
  double identity_sigma = 1.5;
  // Scale of each head axis drawn uniformly from [1 - a, 1 + a]. Default 0.1. In [0, 0.5).
  double max_anisotropy = 0.1;
  // Probability that the head wears expressions, 1 to max_expressions of them at weights
  // uniform in [min_weight, 1]. Defaults 1/3, 3, 0.5.
  double expression_probability = 1.0 / 3.0;
  int max_expressions = 3;
  double min_expression_weight = 0.5;
  // Head turn: uniform yaw, pitch and roll in [-max, max] degrees. Defaults 20, 20, 10.
  double max_yaw_deg = 20.0;
  double max_pitch_deg = 20.0;
  double max_roll_deg = 10.0;
  // The scanner's pixel footprint (ScannerOptions::pixel_size_mm), mm. Default 0.7: a whole
  // head of 80-85k points; 1.15 gives about 30k. In (0, 100].
  double pixel_size_mm = 0.7;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
};

struct HeadCase {
  // The scan case of the whole head. Its ground truth (positions, colours, visibility) is cut to
  // the template's vertices 0..#template-1; its scan_from_template maps head-model
  // coordinates before the identity's anisotropic scale (so not the template's true pose).
  ScanCase scan_case;
  std::string description;  // "identity, scale (x,y,z), expressions, yaw/pitch/roll, unit".
  // The person as scanned, in the model's coordinates (#V by 3, the whole head): identity,
  // expressions, then the per-axis scale `axis_scale`. A similarity maps it onto the ground
  // truth (the scan's frame), so the same person wearing an offset o is head + o * diag(axis_scale).
  Points head;
  Eigen::Vector3d axis_scale = Eigen::Vector3d::Ones();
};

// The person, pose and scan drawn from `seed`; `template_vertices` (the template's vertex
// count, <= #V) gives the prefix of the head that is the template. Throws InputError when the
// options are invalid or the template is larger than the head.
HeadCase MakeHeadCase(const HeadModel& model, const Mesh& template_mesh, std::uint64_t seed,
                      const HeadCaseOptions& options = HeadCaseOptions());

// A 4D sequence of one person of the head model (identity and anisotropic scale from `seed` as
// in MakeHeadCase, no random expressions, facing the camera in millimetres): `frames` scans
// (>= 2) whose expression weights follow `ramps` (ParseExpressionRamps with the model's
// expression_names; from the first frame to the last), the head turning by yaw head_motion_deg
// sin(2 pi t) and pitch head_motion_deg / 2 sin(4 pi t), fresh scanner noise per frame, written
// as synth-sequence writes (dir/frame_NNNNN/ scan and ground truth for the template, the head's
// prefix; dir/sequence.json). Throws InputError for unknown names or invalid arguments.
void WriteHeadSequence(const std::string& dir, const HeadModel& model, const Mesh& template_mesh,
                       const ExpressionRamps& ramps, int frames, double fps, double head_motion_deg,
                       std::uint64_t seed, const HeadCaseOptions& options = HeadCaseOptions());

}  // namespace facefit
