#pragma once
// Synthetic test cases with exact ground truth: a face (a FaceModel identity with expressions, or
// any given face mesh) is placed with its head, hair, neck and shoulders in front of the virtual
// range scanner under a random similarity, scanned, and written to a case folder together with
// the true surface in template topology and the true transform.
//
// Frames: the face's own frame ("template frame": where the face mesh's positions live, any
// unit), the canonical face frame (mm, +y up, +z out of the face; scene.canonical_from_face),
// the camera frame (mm; scanner.h) and the scan frame (the camera frame in the case's unit times
// scale_ratio). The case's truth is scan_from_template: scan = s R template + t.
//
// A case folder holds:
//   scan.<ext>               the scan (.ply/.obj/.wrl: per-vertex colours and UVs into
//                            scan_texture.png; .abs: FRGC layout with the photo as scan.ppm)
//   scan_texture.png         the colour photo registered with the range image (not for .abs)
//   scan_labels.txt          per scan vertex: what it is (0 face, 1 scalp, 2 hair, 3 ear,
//                            4 neck, 5 shoulders, 6 background, 7 eye, 8 spike), one per line
//   ground_truth.ply         the true face in template topology, in scan coordinates (vertex i
//                            is where template vertex i belongs), with its true colours
//   ground_truth.json        scale, rotation (3x3 row-major), translation of scan_from_template,
//                            unit, and the true landmark positions when the face has landmarks
//   ground_truth_visible.txt per template vertex: 1 when the scan measured it (its pixel holds a
//                            valid face point, not a spike, within 1 mm + 3 pixel footprints in
//                            depth), else 0
//   ground_truth_texture.png the true texture in the face's UV layout, when there is one
//   case.json                every parameter and the counts of what was scanned
// The same inputs and seed give the same bytes.

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "facefit/geometry/sim3.h"
#include "facefit/io/frgc_abs.h"
#include "facefit/io/image.h"
#include "facefit/mesh/mesh.h"
#include "facefit/synth/distractors.h"
#include "facefit/synth/face_model.h"
#include "facefit/synth/scanner.h"
#include "facefit/synth/skin_texture.h"

namespace facefit {

// The face a case scans and what only its scan sees.
struct FaceScene {
  // The true surface in its own frame, any unit: positions and triangles (UVs optional).
  Mesh face;
  // Canonical face frame (mm, +y up, +z out of the face) from the face's frame.
  Sim3 canonical_from_face;
  // Measures placing the distractors (canonical frame); for a sequence, those of the neutral
  // face, so the head stays put while the face moves.
  FaceMeasures measures;
  // Face colour: `color` of the per-vertex `color_coordinates` (#V by 2).
  TexCoords color_coordinates;
  ColorFunction color;
  // The true texture in the face's UV layout (empty when the face has no UVs to show it on).
  Image texture;
  // Colours of the distractors (skin tone, hair).
  SkinParameters skin;
  // Surfaces only the scan sees (eyeballs), canonical frame.
  std::vector<SceneSurface> extras;
  // Landmarks of the face (vertex indices), reported in ground_truth.json; may be empty.
  NamedLandmarks landmarks;
  // What the face is (identity, expression, source file), copied into case.json.
  nlohmann::json description = nlohmann::json::object();
};

// A FaceModel face: `identity` wearing `expression`, coloured by `color_mode` with `skin`, with
// eyeballs behind its eye openings when `eyeballs`. Template frame = canonical frame.
// `neutral_measures` places the distractors when given (sequences); else the face is measured.
FaceScene SynthFaceScene(const FaceModel& model, const FaceIdentity& identity,
                         const ExpressionWeights& expression, FaceColorMode color_mode,
                         const SkinParameters& skin, bool eyeballs,
                         const FaceMeasures* neutral_measures = nullptr);

struct MeshFrameOptions {
  // Unit of the mesh: "mm", "cm", "m", or "auto": guessed from the bounding-box diagonal (a face
  // is 200-400 mm across: >= 90 means mm, >= 2.8 cm, else m). Default "auto".
  std::string unit = "auto";
  // Orientation of the mesh: "axes": +y up and +z forward as the template convention; "normal":
  // forward = the area-weighted mean normal, up = +y made orthogonal to it (robust to a tilted
  // face). Default "normal".
  std::string frame = "normal";

  // Throws InputError naming the field for an unknown value.
  void Check() const;
};

// Any face mesh (e.g. ICT-FaceKit in cm, MeshMonk's SIMPOP faces in mm), coloured by
// `color_mode`: skin laid out from the mesh's nose tip (its highest point along forward) and
// width, so brows and lips land only approximately; the checkerboard uses the mesh's per-vertex
// UVs when it has them, else a planar layout. Throws InputError for an empty mesh.
FaceScene MeshFaceScene(const Mesh& mesh, const MeshFrameOptions& frame, FaceColorMode color_mode,
                        const SkinParameters& skin);

struct CaseOptions {
  ScannerOptions scanner;
  DistractorOptions distractors;
  // The head is turned by a uniform angle in [0, max_rotation_deg] about a uniform random axis
  // through the face's centre. Default 30. In [0, 180].
  double max_rotation_deg = 30.0;
  // Then a turn by uniform yaw (about +y), pitch (about +x) and roll (about +z) in [-max, max]
  // degrees each, applied to the canonical face before the random-axis turn. Defaults 0 (none).
  // Each in [0, 90].
  double max_yaw_deg = 0.0;
  double max_pitch_deg = 0.0;
  double max_roll_deg = 0.0;
  // A fixed turn by yaw, pitch and roll (degrees, each in [-90, 90]) of the head about its centre,
  // applied before the random ones: a sequence's head motion (synth-sequence). Default none.
  Eigen::Vector3d head_turn_deg = Eigen::Vector3d::Zero();
  // The face's centre is shifted from the camera's axis (and along it) by a uniform amount in
  // [-max_translation_mm, max_translation_mm] per axis. Default 20. In [0, 10000].
  double max_translation_mm = 20.0;
  // Unit of the scan's coordinates: "mm", "cm" or "m". Default "mm".
  std::string unit = "mm";
  // Extra factor on the scan's coordinates (scan = scale_ratio * camera frame in `unit`), so
  // that template/scan scale ratios from 0.001 to 1000 can be tested. Default 1. In [1e-3, 1e3].
  double scale_ratio = 1.0;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
  // Scan units per millimetre: scale_ratio / (1, 10 or 1000).
  double ScanUnitsPerMm() const;
};

struct ScanCase {
  // The scan in the scan frame: positions, triangles, per-vertex colours from the photo,
  // per-vertex UVs into the photo (u = (col + 0.5) / cols, v = 1 - (row + 0.5) / rows), pixels.
  Mesh scan;
  // The range image the scan was triangulated from (scan frame).
  RangeImage range_image;
  // The registered colour photo, cols by rows.
  Image photo;
  // Per scan vertex: SceneLabel (kLabelSpike for a spike, whatever surface its pixel saw).
  std::vector<int> scan_labels;
  // The true face in template topology, scan frame, with true per-vertex colours (and the
  // face's UVs when it has them).
  Mesh ground_truth;
  // Per template vertex: 1 when the scan measured it (see the file comment).
  std::vector<std::uint8_t> ground_truth_visible;
  // Landmarks of the face and their true positions (scan frame, #L by 3).
  NamedLandmarks landmarks;
  Points landmark_positions;
  // The true texture in the face's UV layout, possibly empty.
  Image ground_truth_texture;
  Sim3 scan_from_template;
  std::string unit;
  // Every parameter and count, as case.json holds it.
  nlohmann::json parameters;
};

// Places `scene` before the scanner with a pose drawn from `seed`, scans it, and assembles the
// case. The pose, hair and clothes depend on `seed` only; noise, dropout and holes on `seed`
// and `frame` (a sequence's frames share the pose and get fresh noise). Throws InputError when
// the options are invalid or the face is not in the camera's view.
ScanCase MakeScanCase(const FaceScene& scene, const CaseOptions& options, std::uint64_t seed,
                      int frame = 0);

// What a synth-scan case draws from its seed and what it is given.
struct SynthFaceOptions {
  // Scan the mean face instead of RandomIdentity(seed). Default false.
  bool mean_identity = false;
  // Expression weights of the face. Default neutral.
  ExpressionWeights expression;
  // Face colour. Default skin (RandomSkin drawn from the seed).
  FaceColorMode color = FaceColorMode::kSkin;
  // Eyeballs behind the eye openings. Default true.
  bool eyeballs = true;

  // Throws InputError naming the expression when a weight is unknown or out of range.
  void Check() const;
};

// The identity and skin a seed gives (RandomIdentity(seed) unless mean_identity; RandomSkin
// from its own stream of the seed).
FaceIdentity SynthIdentity(const SynthFaceOptions& face, std::uint64_t seed);
SkinParameters SynthSkin(std::uint64_t seed);

// synth-scan in one call: the seed's identity and skin wearing face.expression, scanned by
// MakeScanCase(..., seed).
ScanCase MakeSynthScanCase(const FaceModel& model, const SynthFaceOptions& face,
                           const CaseOptions& options, std::uint64_t seed);

// synth-sequence: `frames` scans (frames >= 1) of the seed's identity whose expression weights
// follow the ramps from the first to the last frame, the head turning by yaw
// head_motion_deg sin(2 pi t) and pitch head_motion_deg / 2 sin(4 pi t) (t from 0 at the first
// frame to 1 at the last, so it starts and ends in the seed's pose; head_motion_deg in [0, 45])
// before a fixed camera, and fresh noise per frame, written to dir/frame_00000, dir/frame_00001,
// ... in `format`, plus dir/sequence.json (frames, fps, ramps, the time of each frame).
// `face.expression` is ignored. Throws InputError for invalid arguments.
void WriteSynthSequence(const std::string& dir, const FaceModel& model,
                        const SynthFaceOptions& face, const ExpressionRamps& ramps, int frames,
                        double fps, double head_motion_deg, const CaseOptions& options,
                        std::uint64_t seed, const std::string& format,
                        const nlohmann::json& command = nlohmann::json::object());

// The scan formats WriteScanCase takes: "ply", "obj", "abs", "wrl".
const std::vector<std::string>& ScanFormats();

// Writes the case folder (created when missing; see the file comment), every file atomically.
// Throws InputError for an unknown format or an unwritable folder.
void WriteScanCase(const std::string& dir, const ScanCase& scan_case, const std::string& format);

}  // namespace facefit
