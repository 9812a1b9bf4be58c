#pragma once
// A parametric face model that needs no data: a generic neutral face template (the analytic mean
// face of face_surface.h sampled on a warped grid), identity parameters and expressions, all as
// smooth displacement fields in the template's topology, so any identity can wear any expression
// and the true position of every template vertex is known exactly.
//
// Frame and units of every position here: millimetres, +y up, +z out of the face, x toward the
// subject's left (so "left" names the +x side, as the viewer sees it on the right). The face is
// about 140 mm wide and 190 mm tall, centred near the origin.
//
// Topology: an open mesh with one outer boundary (forehead near the hairline, temples, jaw line,
// under the chin), two almond eye openings and a mouth slit (lips meeting on a closed mouth line,
// 0.6 mm apart at the middle) that the jaw-open expression separates. Triangles are
// counter-clockwise seen from the front (normals toward +z). Vertex i of every generated face is
// the same anatomical point.

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "facefit/mesh/mesh.h"
#include "facefit/synth/face_surface.h"

namespace facefit {

// A named template vertex (an anatomical landmark).
struct NamedLandmark {
  std::string name;
  int vertex = -1;
};
using NamedLandmarks = std::vector<NamedLandmark>;

// Writes one "index # name" line per landmark (0-based indices), atomically. The lines also read
// as a plain vertex-index list (io/landmarks.h ReadVertexIndexList: '#' starts a comment).
void WriteNamedLandmarks(const std::string& path, const NamedLandmarks& landmarks);
// Reads what WriteNamedLandmarks writes; a line without a name gets "landmark_<line>".
// Throws InputError naming the file and line on a malformed line or an empty file.
NamedLandmarks ReadNamedLandmarks(const std::string& path);
// Vertex of the landmark called `name`, or -1.
int FindLandmark(const NamedLandmarks& landmarks, const std::string& name);

struct TemplateOptions {
  // Approximate number of template vertices (the grid spacing is chosen to reach it within a few
  // percent). Default 8000 (a 1.9 mm spacing). Range [500, 200000].
  int target_vertices = 8000;
  // Iterations of tangential relaxation (vertices slide on the analytic surface toward the
  // centroid of their neighbours), which evens out triangles on the steep nose and around the
  // eyes. 0 keeps the raw warped grid. Default 10. Range [0, 100].
  int relax_iterations = 10;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
};

// Identity coefficients in standard deviations of the synthetic population; all zero is the mean
// face. See IdentityParameterNames() for their meaning and order.
struct FaceIdentity {
  // Size NumIdentityParameters(); each in [-3, 3].
  Eigen::VectorXd coefficients;

  static FaceIdentity Mean();
  // Throws InputError naming the parameter when a coefficient is out of range or the size is wrong.
  void Check() const;
};

// face_width, face_height, face_depth, nose_length, nose_width, nose_projection, nose_bridge,
// nose_deviation, jaw_width, chin_projection, chin_height, brow_ridge, forehead_slope,
// lip_fullness, mouth_width, eye_spacing, eye_depth, cheek_fullness, cheekbones. One standard
// deviation is about 3-5% of the face width/height/depth for the global ones and 1.5-3 mm of
// local displacement for the others.
const std::vector<std::string>& IdentityParameterNames();
int NumIdentityParameters();
// Every coefficient drawn from a standard normal (our own Box-Muller on std::mt19937_64 seeded by
// `seed`), clamped to [-2.5, 2.5].
FaceIdentity RandomIdentity(std::uint64_t seed);

// Expression weights by name, each in [0, 1] (0 neutral, 1 full). Missing names weigh 0.
using ExpressionWeights = std::map<std::string, double>;
// jaw_open, smile_left, smile_right, brow_raise, frown, blink, blink_left, blink_right, pucker,
// cheek_puff. blink closes both eyes; blink_left/right one (their sum per eye is clamped to 1).
const std::vector<std::string>& ExpressionNames();
// Parses "name:weight,name:weight" (empty string = neutral). Throws InputError naming `where`
// for an unknown name, a malformed or out-of-range weight, or a repeated name. Names are those
// of `known` (e.g. a head model's), by default the face model's ExpressionNames().
ExpressionWeights ParseExpressionWeights(const std::string& spec, const std::string& where,
                                         const std::vector<std::string>* known = nullptr);
// Throws InputError naming `where` for an unknown name or a weight outside [0, 1].
void CheckExpressionWeights(const ExpressionWeights& weights, const std::string& where,
                            const std::vector<std::string>* known = nullptr);

// Expression ramps of a sequence: name -> its weights at evenly spaced keys from the first frame
// (key 0) to the last (a single key holds constant).
using ExpressionRamps = std::map<std::string, std::vector<double>>;
// Parses "name:w0:w1:...,name:w" ("jaw_open:0:1:0" opens and closes the jaw). Throws InputError
// naming `where` as ParseExpressionWeights does.
ExpressionRamps ParseExpressionRamps(const std::string& spec, const std::string& where,
                                     const std::vector<std::string>* known = nullptr);
// The weights a fraction `t` in [0, 1] along the ramps (piecewise linear between the keys).
ExpressionWeights ExpressionsAlongRamps(const ExpressionRamps& ramps, double t);

class FaceModel {
 public:
  // Builds the template (about 0.4 s at 8k vertices, 1.9 s at 40k on one core: the relaxation
  // evaluates the analytic surface a few times per vertex and iteration). Throws InputError when
  // the options are invalid.
  explicit FaceModel(const TemplateOptions& options = {});

  // The neutral mean face: positions (mm), triangles, per-vertex UVs in [0, 1]^2 (a cylindrical
  // layout: u along s, v along y, same scale on both so the texture is not stretched).
  const Mesh& template_mesh() const { return template_; }
  int num_vertices() const { return template_.num_vertices(); }
  // At least 16 landmarks: eye corners, nasion, nose tip, subnasale, alae, mouth corners, lips,
  // chin, menton, glabella (names prefixed left_/right_ for the subject's sides).
  const NamedLandmarks& landmarks() const { return landmarks_; }
  // Surface coordinates (s, y) of every vertex of the neutral face (#V by 2, mm): where the
  // vertex samples the analytic surface. The skin texture is laid out on them.
  const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>& surface_coordinates() const {
    return surface_coordinates_;
  }
  // Surface coordinates (mm) of a texture coordinate of the template's UV layout.
  static Eigen::Vector2d SurfaceCoordinatesOfUv(const Eigen::Vector2d& uv);

  // Positions of `identity` wearing `expression` (#V by 3, mm, template frame). Throws
  // InputError for invalid coefficients or weights.
  Points Generate(const FaceIdentity& identity, const ExpressionWeights& expression = {}) const;
  // template_mesh() with its positions replaced by Generate(identity, expression).
  Mesh GenerateMesh(const FaceIdentity& identity, const ExpressionWeights& expression = {}) const;

  // Centres (mm, template frame) of the eyeballs seen through the eye openings of `identity`;
  // radius FaceLayout::kEyeballRadius. Used by the scanner as geometry only a scan has.
  struct Eyeballs {
    Eigen::Vector3d left = Eigen::Vector3d::Zero();
    Eigen::Vector3d right = Eigen::Vector3d::Zero();
  };
  Eyeballs GenerateEyeballs(const FaceIdentity& identity) const;

 private:
  // Surface coordinates of vertex i with the given eye closures (0 open, 1 closed) per eye: the
  // neutral opening warp undone and a fraction 1 - closure of it redone, so the lids slide over
  // the closed-lid surface until they meet on the eye row.
  Eigen::Vector2d WarpedCoordinates(int i, double left_closure, double right_closure) const;
  // Identity + expression displacement (before the global scalings) of `point`, a point of the
  // mean face (eyes possibly closed) at surface coordinates q, lip side `mouth_side` (+1 upper,
  // -1 lower, 0 neither).
  Eigen::Vector3d Displacement(const Eigen::Vector3d& point, const Eigen::Vector2d& q, int mouth_side,
                               const FaceIdentity& identity,
                               const ExpressionWeights& expression) const;

  FaceSurface surface_;
  Mesh template_;
  NamedLandmarks landmarks_;
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> surface_coordinates_;
  // Side of each vertex relative to the eye row and the mouth row: +1 above, -1 below, 0 on the
  // row outside a slit.
  std::vector<int> eye_side_;
  std::vector<int> mouth_side_;
};

// The neutral template of FaceModel(options), and its landmarks in *landmarks when not null.
Mesh MakeFaceTemplate(const TemplateOptions& options, NamedLandmarks* landmarks);

}  // namespace facefit
