#pragma once
// Geometry a real range scan carries besides the face: scalp and back of head (joined to the
// face's outline), a hair cap, ears, neck, shoulders, eyeballs behind eye openings, and a
// background wall. These are what make a naive alignment fail (method.md sections 7-8), so they
// are placed relative to the face from its measured size.
//
// Frame and units: the canonical face frame in millimetres (+y up, +z out of the face, x toward
// the subject's left), except the background plane, which is in the camera frame.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "facefit/mesh/mesh.h"
#include "facefit/synth/random.h"
#include "facefit/synth/scanner.h"
#include "facefit/synth/skin_texture.h"

namespace facefit {

// Labels of scene surfaces (RangeScan::labels, the per-vertex labels of a case's scan).
enum SceneLabel : int {
  kLabelFace = 0,
  kLabelScalp = 1,
  kLabelHair = 2,
  kLabelEar = 3,
  kLabelNeck = 4,
  kLabelShoulders = 5,
  kLabelBackground = 6,
  kLabelEye = 7,
  // Not a surface: a scan point the scanner got wrong (ScannerOptions::spike_fraction); only in
  // ScanCase::scan_labels, which give it in place of the surface its pixel saw.
  kLabelSpike = 8,
};
// "face", "scalp", "hair", "ear", "neck", "shoulders", "background", "eye", "spike"; "none"
// otherwise.
std::string SceneLabelName(int label);

struct DistractorOptions {
  // Skin of the scalp, temples and back of the head, cut away where the face is and bent to meet
  // the face's outline (about 1.5 mm behind it, overlapping it by 4 mm). Default true.
  bool scalp = true;
  // A hair cap over the scalp above a hairline just above the face's top. Default true.
  bool hair = true;
  // Ears at the sides of the head. Default true.
  bool ears = true;
  // Neck below the chin. Default true.
  bool neck = true;
  // Shoulders and upper chest. Default true.
  bool shoulders = true;
  // A wall behind the head facing the camera. Default false.
  bool background = false;
  // Distance (mm) of the background wall behind the front of the face. Default 500. In
  // [10, 100000].
  double background_gap_mm = 500.0;
  // Fraction of hair pixels with no measurement (scanners lose dark, fuzzy hair). Default 0.3.
  // In [0, 1].
  double hair_dropout = 0.3;
  // Depth noise on hair relative to skin. Default 3. In [0, 100].
  double hair_noise_scale = 3.0;
  // Edge length (mm) of the distractor meshes. Default 3. In [0.5, 50].
  double tessellation_mm = 3.0;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
};

// What places the distractors: measures of a face mesh in the canonical face frame (mm).
struct FaceMeasures {
  double width = 0.0;     // Extent along x.
  double center_x = 0.0;  // Middle of the x extent.
  double top_y = 0.0;     // Highest y (forehead).
  double front_z = 0.0;   // Highest z (nose tip).
  // Centre of the bounding box: the head turns about it.
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  // The outer boundary loop (the longest one), in order; empty for a closed mesh.
  std::vector<Eigen::Vector3d> outline;
};
// Measures `face` (positions in the canonical frame, mm).
FaceMeasures MeasureFace(const Mesh& face);

// Scalp, hair, ears, neck and shoulders as switched on in `options`, in the canonical frame.
// Scalp, hair and ears need an outline (an open face); they are left out for a closed mesh.
// `random` varies hair thickness and hairline height; `skin` gives the colours.
std::vector<SceneSurface> MakeHeadDistractors(const FaceMeasures& face, const DistractorOptions& options,
                                              const SkinParameters& skin, Random* random);

// An eyeball: a sphere of `radius` (mm) at `center` with white sclera, an iris of `iris` colour
// and a black pupil around `forward` (unit). Label kLabelEye.
SceneSurface MakeEyeball(const Eigen::Vector3d& center, double radius, const Eigen::Vector3d& forward,
                         const Eigen::Vector3d& iris, double tessellation_mm);

// A wall facing the camera at depth `depth_mm` (camera frame, z = -depth_mm), covering the
// camera's whole view. Label kLabelBackground.
SceneSurface MakeBackgroundWall(const RangeCamera& camera, double depth_mm);

}  // namespace facefit
