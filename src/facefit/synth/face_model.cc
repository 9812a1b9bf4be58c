#include "facefit/synth/face_model.h"

#include <glog/logging.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "facefit/mesh/topology.h"
#include "facefit/synth/random.h"
#include "facefit/synth/smooth_functions.h"
#include "facefit/util/atomic_file.h"
#include "facefit/util/errors.h"

namespace facefit {
namespace {

using synth_internal::Gauss;
using synth_internal::GaussPair;
using synth_internal::SmoothStep;
using L = FaceLayout;
using Coordinates = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;

// Stream ids of Random, so the identity of a seed never depends on other draws.
constexpr std::uint64_t kIdentityStream = 1;
// Random identities stay within this many standard deviations.
constexpr double kRandomIdentityClamp = 2.5;
// Valid coefficient range.
constexpr double kIdentityLimit = 3.0;
// UV layout: u = (s + kUvHalfRange) / (2 kUvHalfRange), v = (y - kBottomY) / (2 kUvHalfRange).
constexpr double kUvHalfRange = 95.0;
// The eye-opening warp pushes grid rows above (below) the eye row away over this height (mm).
constexpr double kUpperLidFalloff = 25.0;
constexpr double kLowerLidFalloff = 12.0;
// The rest lip gap fades over this height above and below the mouth row (mm).
constexpr double kLipGapFalloff = 6.0;
// Maximal jaw rotation (degrees) at jaw_open = 1, about a transverse axis through kJawPivot.
constexpr double kJawOpenDeg = 16.0;
const Eigen::Vector3d kJawPivot(0.0, -25.0, -85.0);

enum IdentityParameter {
  kFaceWidth,
  kFaceHeight,
  kFaceDepth,
  kNoseLength,
  kNoseWidth,
  kNoseProjection,
  kNoseBridge,
  kNoseDeviation,
  kJawWidth,
  kChinProjection,
  kChinHeight,
  kBrowRidge,
  kForeheadSlope,
  kLipFullness,
  kMouthWidth,
  kEyeSpacing,
  kEyeDepth,
  kCheekFullness,
  kCheekbones,
  kNumIdentity
};

// 1 - t^2 on |t| < 1 (an almond-shaped opening profile), 0 outside.
double Almond(double t) { return std::abs(t) < 1.0 ? 1.0 - t * t : 0.0; }

// Opening height profile of the eye with centre cs at s (0 outside the eye).
double EyeProfile(double s, double cs) {
  const double half = 0.5 * (L::kEyeOuterS - L::kEyeInnerS);
  return Almond((s - cs) / half);
}

// Mouth-line profile (0 beyond the corners).
double MouthProfile(double s) { return Almond(s / L::kMouthCornerS); }

// A template grid before warping: vertices with grid coordinates and row-side flags, triangles.
struct Grid {
  std::vector<Eigen::Vector2d> coordinates;
  std::vector<int> eye_side;
  std::vector<int> mouth_side;
  std::vector<Eigen::Vector3i> triangles;
  // Mirror image (s -> -s) of every vertex; itself on the midline.
  std::vector<int> mirror;
};

// s positions of a row, mirror-symmetric: [0, half] split at `breaks` (ascending, inside),
// each piece divided into pieces of about `spacing`, then mirrored onto [-half, 0).
std::vector<double> RowPositions(double half, const std::vector<double>& breaks, double spacing) {
  std::vector<double> knots = {0.0};
  for (double b : breaks) knots.push_back(b);
  knots.push_back(half);
  std::vector<double> right;
  for (size_t k = 0; k + 1 < knots.size(); ++k) {
    const int n = std::max(1, static_cast<int>(std::lround((knots[k + 1] - knots[k]) / spacing)));
    for (int i = 0; i < n; ++i) right.push_back(knots[k] + (knots[k + 1] - knots[k]) * i / n);
  }
  right.push_back(half);
  std::vector<double> positions;
  for (size_t k = right.size() - 1; k > 0; --k) positions.push_back(-right[k]);
  positions.insert(positions.end(), right.begin(), right.end());
  return positions;
}

// Zips two rows of vertices (ids with their s positions, ascending from a shared start) into a
// strip of triangles, always taking the shorter new diagonal. `flip` reverses the winding (for
// the mirrored half of a row).
void ZipRows(const std::vector<int>& low, const std::vector<double>& low_s, const std::vector<int>& up,
             const std::vector<double>& up_s, double dy, bool flip, std::vector<Eigen::Vector3i>* triangles) {
  auto add = [&](int a, int b, int c) {
    triangles->push_back(flip ? Eigen::Vector3i(a, c, b) : Eigen::Vector3i(a, b, c));
  };
  size_t i = 0, k = 0;
  while (i + 1 < low.size() || k + 1 < up.size()) {
    bool advance_low;
    if (i + 1 >= low.size()) {
      advance_low = false;
    } else if (k + 1 >= up.size()) {
      advance_low = true;
    } else {
      advance_low = std::hypot(low_s[i + 1] - up_s[k], dy) <= std::hypot(up_s[k + 1] - low_s[i], dy);
    }
    if (advance_low) {
      add(low[i], low[i + 1], up[k]);
      ++i;
    } else {
      add(low[i], up[k + 1], up[k]);
      ++k;
    }
  }
}

bool InsideSlit(double s, const std::vector<std::pair<double, double>>& slits) {
  return std::any_of(slits.begin(), slits.end(),
                     [&](const auto& slit) { return s > slit.first && s < slit.second; });
}

Grid BuildGrid(const FaceSurface& surface, double spacing) {
  // Rows evenly spaced in profile arc length, with the mouth and eye rows exactly on rows.
  const double heights[] = {L::kBottomY, L::kMouthY, L::kEyeY, L::kTopY};
  std::vector<double> rows;
  int mouth_row = -1, eye_row = -1;
  for (int segment = 0; segment < 3; ++segment) {
    const double a = surface.ProfileArcLength(heights[segment]);
    const double b = surface.ProfileArcLength(heights[segment + 1]);
    const int n = std::max(2, static_cast<int>(std::lround((b - a) / spacing)));
    if (segment == 1) mouth_row = static_cast<int>(rows.size());
    if (segment == 2) eye_row = static_cast<int>(rows.size());
    for (int i = 0; i < n; ++i) {
      rows.push_back(i == 0 ? heights[segment] : surface.HeightAtProfileArcLength(a + (b - a) * i / n));
    }
  }
  rows.push_back(L::kTopY);

  const std::vector<std::pair<double, double>> eye_slits = {{-L::kEyeOuterS, -L::kEyeInnerS},
                                                            {L::kEyeInnerS, L::kEyeOuterS}};
  const std::vector<std::pair<double, double>> mouth_slits = {
      {-L::kMouthCornerS, L::kMouthCornerS}};
  Grid grid;
  // Per row: ids of its vertices as seen from the strip below and from the strip above.
  std::vector<std::vector<int>> ids_below(rows.size()), ids_above(rows.size());
  std::vector<std::vector<double>> positions(rows.size());
  for (size_t j = 0; j < rows.size(); ++j) {
    const double y = rows[j];
    const bool is_eye = static_cast<int>(j) == eye_row;
    const bool is_mouth = static_cast<int>(j) == mouth_row;
    std::vector<double> breaks;
    if (is_eye) breaks = {L::kEyeInnerS, L::kEyeOuterS};
    if (is_mouth) breaks = {L::kMouthCornerS};
    positions[j] = RowPositions(surface.OutlineHalfWidth(y), breaks, spacing);
    for (double s : positions[j]) {
      const int eye_side = is_eye ? 0 : (y > L::kEyeY ? 1 : -1);
      const int mouth_side = is_mouth ? 0 : (y > L::kMouthY ? 1 : -1);
      const bool slit = (is_eye && InsideSlit(s, eye_slits)) || (is_mouth && InsideSlit(s, mouth_slits));
      auto add = [&](int eye, int mouth) {
        grid.coordinates.emplace_back(s, y);
        grid.eye_side.push_back(eye);
        grid.mouth_side.push_back(mouth);
        return static_cast<int>(grid.coordinates.size()) - 1;
      };
      if (slit) {
        // Two copies: the lower one closes the strip below, the upper one the strip above.
        const int lower = add(is_eye ? -1 : eye_side, is_mouth ? -1 : mouth_side);
        const int upper = add(is_eye ? 1 : eye_side, is_mouth ? 1 : mouth_side);
        ids_below[j].push_back(lower);
        ids_above[j].push_back(upper);
      } else {
        const int id = add(eye_side, mouth_side);
        ids_below[j].push_back(id);
        ids_above[j].push_back(id);
      }
    }
  }
  grid.mirror.assign(grid.coordinates.size(), -1);
  for (size_t j = 0; j < rows.size(); ++j) {
    const size_t n = positions[j].size();
    for (size_t k = 0; k < n; ++k) {
      grid.mirror[ids_below[j][k]] = ids_below[j][n - 1 - k];
      grid.mirror[ids_above[j][k]] = ids_above[j][n - 1 - k];
    }
  }
  // Zip each pair of rows, the right half (s >= 0, from the midline out) and its mirror image, so
  // that the mesh is mirror-symmetric (s = 0 is a vertex of every row).
  for (size_t j = 0; j + 1 < rows.size(); ++j) {
    for (const bool right : {true, false}) {
      std::vector<int> low, up;
      std::vector<double> low_s, up_s;
      auto half = [&](const std::vector<int>& ids, const std::vector<double>& s, std::vector<int>* out_ids,
                      std::vector<double>* out_s) {
        const size_t middle = s.size() / 2;  // Index of s = 0.
        if (right) {
          for (size_t k = middle; k < s.size(); ++k) {
            out_ids->push_back(ids[k]);
            out_s->push_back(s[k]);
          }
        } else {
          for (size_t k = middle + 1; k-- > 0;) {
            out_ids->push_back(ids[k]);
            out_s->push_back(-s[k]);
          }
        }
      };
      half(ids_above[j], positions[j], &low, &low_s);
      half(ids_below[j + 1], positions[j + 1], &up, &up_s);
      ZipRows(low, low_s, up, up_s, rows[j + 1] - rows[j], !right, &grid.triangles);
    }
  }
  return grid;
}

// Forward-difference Jacobian of the surface at q, where it evaluates to `at`: 3 by 2 (d/ds,
// d/dy). Accurate to ~1e-5 relative, plenty for a relaxation step.
Eigen::Matrix<double, 3, 2> SurfaceJacobian(const FaceSurface& surface, const Eigen::Vector2d& q,
                                            const Eigen::Vector3d& at) {
  constexpr double kDelta = 1e-5;
  Eigen::Matrix<double, 3, 2> jacobian;
  jacobian.col(0) = (surface.Evaluate(q.x() + kDelta, q.y()) - at) / kDelta;
  jacobian.col(1) = (surface.Evaluate(q.x(), q.y() + kDelta) - at) / kDelta;
  return jacobian;
}

// Unit normal of the surface at q by central differences (mirror-symmetric, unlike forward ones).
Eigen::Vector3d SurfaceNormal(const FaceSurface& surface, const Eigen::Vector2d& q) {
  constexpr double kDelta = 1e-5;
  const Eigen::Vector3d ds = surface.Evaluate(q.x() + kDelta, q.y()) - surface.Evaluate(q.x() - kDelta, q.y());
  const Eigen::Vector3d dy = surface.Evaluate(q.x(), q.y() + kDelta) - surface.Evaluate(q.x(), q.y() - kDelta);
  return ds.cross(dy).normalized();
}

// Index of the vertex minimising `score` among those passing `keep`; -1 when none does.
template <typename Keep, typename Score>
int ArgMin(int n, Keep keep, Score score) {
  int best = -1;
  double best_score = 0.0;
  for (int i = 0; i < n; ++i) {
    if (!keep(i)) continue;
    const double value = score(i);
    if (best < 0 || value < best_score) {
      best = i;
      best_score = value;
    }
  }
  return best;
}

double Weight(const ExpressionWeights& weights, const std::string& name) {
  const auto it = weights.find(name);
  return it == weights.end() ? 0.0 : it->second;
}

// Surface coordinates of a grid vertex of the neutral face: the eyes opened into almonds (rows
// above / below the eye row pushed away, fading over the falloff heights) and the lips parted by
// the rest gap. `eye_side` / `mouth_side`: +1 above the row, -1 below, 0 on the row outside slits.
Eigen::Vector2d OpeningWarp(const Eigen::Vector2d& grid, int eye_side, int mouth_side) {
  const double s = grid.x(), y = grid.y();
  double dy = 0.0;
  const double eye_profile = EyeProfile(s, L::EyeCenterS()) + EyeProfile(s, -L::EyeCenterS());
  if (eye_side > 0) {
    dy += L::kUpperLidOpening * eye_profile * (1.0 - SmoothStep(0.0, kUpperLidFalloff, y - L::kEyeY));
  } else if (eye_side < 0) {
    dy -= L::kLowerLidOpening * eye_profile * (1.0 - SmoothStep(0.0, kLowerLidFalloff, L::kEyeY - y));
  }
  const double half_gap = 0.5 * L::kRestLipGap * MouthProfile(s);
  if (mouth_side > 0) {
    dy += half_gap * (1.0 - SmoothStep(0.0, kLipGapFalloff, y - L::kMouthY));
  } else if (mouth_side < 0) {
    dy -= half_gap * (1.0 - SmoothStep(0.0, kLipGapFalloff, L::kMouthY - y));
  }
  return Eigen::Vector2d(s, y + dy);
}

}  // namespace

void WriteNamedLandmarks(const std::string& path, const NamedLandmarks& landmarks) {
  std::ostringstream out;
  out << "# facefit landmarks: 0-based vertex index, then '#' and the landmark's name\n";
  for (const NamedLandmark& landmark : landmarks) {
    out << landmark.vertex << " # " << landmark.name << "\n";
  }
  WriteFileAtomically(path, out.str());
}

NamedLandmarks ReadNamedLandmarks(const std::string& path) {
  std::ifstream in(path);
  if (!in) ThrowExpected(path, "a readable landmark file", "no such file or unreadable");
  NamedLandmarks landmarks;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const size_t hash = line.find('#');
    const std::string body = line.substr(0, hash);
    std::istringstream fields(body);
    long long index;
    if (!(fields >> index)) {
      std::string rest;
      if (std::istringstream(body) >> rest) {
        ThrowExpected(path + ":" + std::to_string(line_number), "a vertex index", "'" + rest + "'");
      }
      continue;  // Blank or comment-only line.
    }
    std::string extra;
    if (fields >> extra) {
      ThrowExpected(path + ":" + std::to_string(line_number), "one index per line",
                    "'" + extra + "' after the index");
    }
    if (index < 0 || index > std::numeric_limits<int>::max()) {
      ThrowExpected(path + ":" + std::to_string(line_number), "an index >= 0",
                    std::to_string(index));
    }
    std::string name;
    if (hash != std::string::npos) std::istringstream(line.substr(hash + 1)) >> name;
    if (name.empty()) name = "landmark_" + std::to_string(line_number);
    landmarks.push_back({name, static_cast<int>(index)});
  }
  if (landmarks.empty()) ThrowExpected(path, "at least one landmark", "none");
  return landmarks;
}

int FindLandmark(const NamedLandmarks& landmarks, const std::string& name) {
  for (const NamedLandmark& landmark : landmarks) {
    if (landmark.name == name) return landmark.vertex;
  }
  return -1;
}

void TemplateOptions::Check() const {
  if (target_vertices < 500 || target_vertices > 200000) {
    ThrowExpected("TemplateOptions.target_vertices", "a vertex count in [500, 200000]",
                  std::to_string(target_vertices));
  }
  if (relax_iterations < 0 || relax_iterations > 100) {
    ThrowExpected("TemplateOptions.relax_iterations", "an iteration count in [0, 100]",
                  std::to_string(relax_iterations));
  }
}

const std::vector<std::string>& IdentityParameterNames() {
  static const std::vector<std::string> names = {
      "face_width",   "face_height",     "face_depth",   "nose_length",    "nose_width",
      "nose_projection", "nose_bridge",  "nose_deviation", "jaw_width",    "chin_projection",
      "chin_height",  "brow_ridge",      "forehead_slope", "lip_fullness", "mouth_width",
      "eye_spacing",  "eye_depth",       "cheek_fullness", "cheekbones"};
  static_assert(kNumIdentity == 19, "names and enum must agree");
  return names;
}

int NumIdentityParameters() { return kNumIdentity; }

FaceIdentity FaceIdentity::Mean() {
  FaceIdentity identity;
  identity.coefficients = Eigen::VectorXd::Zero(kNumIdentity);
  return identity;
}

void FaceIdentity::Check() const {
  if (coefficients.size() != kNumIdentity) {
    ThrowExpected("FaceIdentity.coefficients", std::to_string(kNumIdentity) + " coefficients",
                  std::to_string(coefficients.size()));
  }
  for (int k = 0; k < kNumIdentity; ++k) {
    if (!(std::abs(coefficients[k]) <= kIdentityLimit)) {
      ThrowExpected("FaceIdentity." + IdentityParameterNames()[k],
                    "a coefficient in [-3, 3] standard deviations", std::to_string(coefficients[k]));
    }
  }
}

FaceIdentity RandomIdentity(std::uint64_t seed) {
  Random random(seed, kIdentityStream);
  FaceIdentity identity = FaceIdentity::Mean();
  for (int k = 0; k < kNumIdentity; ++k) {
    identity.coefficients[k] = std::clamp(random.Normal(), -kRandomIdentityClamp, kRandomIdentityClamp);
  }
  return identity;
}

const std::vector<std::string>& ExpressionNames() {
  static const std::vector<std::string> names = {
      "jaw_open", "smile_left",  "smile_right", "brow_raise", "frown",
      "blink",    "blink_left",  "blink_right", "pucker",     "cheek_puff"};
  return names;
}

void CheckExpressionWeights(const ExpressionWeights& weights, const std::string& where,
                            const std::vector<std::string>* known) {
  const std::vector<std::string>& names = known != nullptr ? *known : ExpressionNames();
  for (const auto& [name, weight] : weights) {
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      std::string valid;
      for (const std::string& n : names) valid += (valid.empty() ? "" : "|") + n;
      ThrowExpected(where, "an expression name (" + valid + ")", "'" + name + "'");
    }
    if (!(weight >= 0.0 && weight <= 1.0)) {
      ThrowExpected(where + ": " + name, "a weight in [0, 1]", std::to_string(weight));
    }
  }
}

ExpressionWeights ParseExpressionWeights(const std::string& spec, const std::string& where,
                                         const std::vector<std::string>* known) {
  ExpressionWeights weights;
  std::stringstream items(spec);
  std::string item;
  while (std::getline(items, item, ',')) {
    if (item.empty()) continue;
    const size_t colon = item.find(':');
    if (colon == std::string::npos) {
      ThrowExpected(where, "NAME:WEIGHT items separated by commas", "'" + item + "'");
    }
    const std::string name = item.substr(0, colon);
    const std::string value = item.substr(colon + 1);
    char* end = nullptr;
    const double weight = std::strtod(value.c_str(), &end);
    if (value.empty() || end != value.c_str() + value.size()) {
      ThrowExpected(where + ": " + name, "a number", "'" + value + "'");
    }
    if (!weights.emplace(name, weight).second) {
      ThrowExpected(where, "each expression at most once", "'" + name + "' twice");
    }
  }
  CheckExpressionWeights(weights, where, known);
  return weights;
}

ExpressionRamps ParseExpressionRamps(const std::string& spec, const std::string& where,
                                     const std::vector<std::string>* known) {
  ExpressionRamps ramps;
  std::stringstream items(spec);
  std::string item;
  while (std::getline(items, item, ',')) {
    if (item.empty()) continue;
    std::vector<std::string> fields;
    std::stringstream parts(item);
    std::string part;
    while (std::getline(parts, part, ':')) fields.push_back(part);
    if (fields.size() < 2) {
      ThrowExpected(where, "NAME:W0:W1:... (or NAME:W) items separated by commas",
                    "'" + item + "'");
    }
    std::vector<double> keys;
    for (size_t i = 1; i < fields.size(); ++i) {
      keys.push_back(
          ParseExpressionWeights(fields[0] + ":" + fields[i], where, known).begin()->second);
    }
    if (!ramps.emplace(fields[0], keys).second) {
      ThrowExpected(where, "each expression at most once", "'" + fields[0] + "' twice");
    }
  }
  return ramps;
}

ExpressionWeights ExpressionsAlongRamps(const ExpressionRamps& ramps, double t) {
  ExpressionWeights weights;
  for (const auto& [name, keys] : ramps) {
    const double at = std::clamp(t, 0.0, 1.0) * (keys.size() - 1);
    const size_t key = std::min(static_cast<size_t>(at), keys.size() - 1);
    const double next = key + 1 < keys.size() ? keys[key + 1] : keys[key];
    weights[name] = keys[key] + (at - key) * (next - keys[key]);
  }
  return weights;
}

Eigen::Vector2d FaceModel::SurfaceCoordinatesOfUv(const Eigen::Vector2d& uv) {
  return Eigen::Vector2d(uv.x() * 2 * kUvHalfRange - kUvHalfRange,
                         uv.y() * 2 * kUvHalfRange + L::kBottomY);
}

FaceModel::FaceModel(const TemplateOptions& options) {
  options.Check();
  // Parameter-domain area, so the spacing can be chosen for the requested vertex count; then one
  // correction from the count actually obtained.
  double area = 0.0;
  constexpr double kAreaStep = 0.5;
  for (double y = L::kBottomY; y < L::kTopY; y += kAreaStep) {
    const double dl = surface_.ProfileArcLength(y + kAreaStep) - surface_.ProfileArcLength(y);
    area += 2 * surface_.OutlineHalfWidth(y + 0.5 * kAreaStep) * dl;
  }
  double spacing = std::sqrt(area / options.target_vertices);
  Grid grid = BuildGrid(surface_, spacing);
  for (int attempt = 0; attempt < 2; ++attempt) {
    const double ratio = static_cast<double>(grid.coordinates.size()) / options.target_vertices;
    if (std::abs(ratio - 1.0) < 0.02) break;
    spacing *= std::sqrt(ratio);
    grid = BuildGrid(surface_, spacing);
  }
  const int n = static_cast<int>(grid.coordinates.size());
  eye_side_ = grid.eye_side;
  mouth_side_ = grid.mouth_side;
  template_.triangles.resize(static_cast<Eigen::Index>(grid.triangles.size()), 3);
  for (size_t f = 0; f < grid.triangles.size(); ++f) {
    template_.triangles.row(static_cast<Eigen::Index>(f)) = grid.triangles[f].transpose();
  }

  Coordinates q(n, 2);
  for (int i = 0; i < n; ++i) {
    q.row(i) = OpeningWarp(grid.coordinates[i], eye_side_[i], mouth_side_[i]).transpose();
  }

  // Tangential relaxation on the analytic surface; boundary vertices (outline, eye and mouth
  // openings) stay where the grid put them.
  const std::vector<bool> boundary = BoundaryVertexFlags(template_.triangles, n);
  const std::vector<std::vector<int>> rings = OneRings(template_.triangles, n);
  Points x(n, 3);
  for (int i = 0; i < n; ++i) x.row(i) = surface_.Evaluate(q(i, 0), q(i, 1)).transpose();
  for (int iteration = 0; iteration < options.relax_iterations; ++iteration) {
    Coordinates next = q;
    for (int i = 0; i < n; ++i) {
      if (boundary[i] || rings[i].empty()) continue;
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      for (int j : rings[i]) centroid += x.row(j).transpose();
      centroid /= static_cast<double>(rings[i].size());
      const Eigen::Vector2d qi = q.row(i).transpose();
      const Eigen::Matrix<double, 3, 2> jacobian = SurfaceJacobian(surface_, qi, x.row(i).transpose());
      const Eigen::Vector2d step = (jacobian.transpose() * jacobian)
                                       .ldlt()
                                       .solve(jacobian.transpose() * (centroid - x.row(i).transpose()));
      // Half steps: the Jacobian is local and neighbours move too.
      next.row(i) = (qi + 0.5 * step).transpose();
    }
    // Keep the mirror symmetry exact (rounding in the neighbour sums would slowly break it).
    for (int i = 0; i < n; ++i) {
      const int m = grid.mirror[i];
      q(i, 0) = 0.5 * (next(i, 0) - next(m, 0));
      q(i, 1) = 0.5 * (next(i, 1) + next(m, 1));
    }
    for (int i = 0; i < n; ++i) x.row(i) = surface_.Evaluate(q(i, 0), q(i, 1)).transpose();
  }
  surface_coordinates_ = q;
  template_.positions = x;
  template_.uvs.resize(n, 2);
  for (int i = 0; i < n; ++i) {
    template_.uvs(i, 0) = (q(i, 0) + kUvHalfRange) / (2 * kUvHalfRange);
    template_.uvs(i, 1) = (q(i, 1) - L::kBottomY) / (2 * kUvHalfRange);
  }

  // Landmarks on the neutral face.
  auto grid_s = [&](int i) { return grid.coordinates[i].x(); };
  auto grid_y = [&](int i) { return grid.coordinates[i].y(); };
  auto z = [&](int i) { return x(i, 2); };
  auto midline = [&](int i) { return grid_s(i) == 0.0; };
  auto at = [&](double s, double y, int side_filter) {
    return ArgMin(
        n, [&](int i) { return side_filter == 0 || eye_side_[i] == side_filter; },
        [&](int i) { return std::hypot(grid_s(i) - s, grid_y(i) - y); });
  };
  const double eye = L::EyeCenterS();
  landmarks_ = {
      {"right_eye_outer", at(-L::kEyeOuterS, L::kEyeY, 0)},
      {"right_eye_inner", at(-L::kEyeInnerS, L::kEyeY, 0)},
      {"left_eye_inner", at(L::kEyeInnerS, L::kEyeY, 0)},
      {"left_eye_outer", at(L::kEyeOuterS, L::kEyeY, 0)},
      {"right_upper_lid", at(-eye, L::kEyeY, 1)},
      {"right_lower_lid", at(-eye, L::kEyeY, -1)},
      {"left_upper_lid", at(eye, L::kEyeY, 1)},
      {"left_lower_lid", at(eye, L::kEyeY, -1)},
      {"glabella", ArgMin(n, [&](int i) { return midline(i) && grid_y(i) > 28 && grid_y(i) < 45; },
                          [&](int i) { return -z(i); })},
      {"nasion", ArgMin(n, [&](int i) { return midline(i) && grid_y(i) > 12 && grid_y(i) < 34; },
                        [&](int i) { return z(i); })},
      {"nose_tip", ArgMin(n, [&](int i) { return midline(i) && grid_y(i) > -30 && grid_y(i) < 0; },
                          [&](int i) { return -z(i); })},
      {"subnasale", ArgMin(n, [&](int i) { return midline(i) && grid_y(i) > -40 && grid_y(i) < -26; },
                           [&](int i) { return z(i); })},
      {"right_alar", at(-19, -24, 0)},
      {"left_alar", at(19, -24, 0)},
      {"right_mouth_corner", at(-L::kMouthCornerS, L::kMouthY, 0)},
      {"left_mouth_corner", at(L::kMouthCornerS, L::kMouthY, 0)},
      {"upper_lip", ArgMin(n, [&](int i) { return midline(i) && mouth_side_[i] > 0 && grid_y(i) < -38; },
                           [&](int i) { return -z(i); })},
      {"lower_lip", ArgMin(n, [&](int i) { return midline(i) && mouth_side_[i] < 0 && grid_y(i) > -62; },
                           [&](int i) { return -z(i); })},
      {"chin", ArgMin(n, [&](int i) { return midline(i) && grid_y(i) > -98 && grid_y(i) < -70; },
                      [&](int i) { return -z(i); })},
      {"menton", ArgMin(n, [&](int i) { return midline(i); }, [&](int i) { return grid_y(i); })},
  };
  for (const NamedLandmark& landmark : landmarks_) CHECK_GE(landmark.vertex, 0) << landmark.name;
  template_.CheckConsistent();
}

Eigen::Vector2d FaceModel::WarpedCoordinates(int i, double left_closure, double right_closure) const {
  Eigen::Vector2d q = surface_coordinates_.row(i).transpose();
  const double eye = L::EyeCenterS();
  const double closure = q.x() > 0 ? left_closure : right_closure;
  const double profile = EyeProfile(q.x(), q.x() > 0 ? eye : -eye);
  if (closure == 0.0 || profile == 0.0 || eye_side_[i] == 0) return q;
  // Undo the opening warp (monotone in y: solve by bisection), then redo a fraction of it.
  const int side = eye_side_[i];
  const double opening = side > 0 ? L::kUpperLidOpening * profile : L::kLowerLidOpening * profile;
  auto warped = [&](double grid_y, double fraction) {
    const double distance = side * (grid_y - L::kEyeY);
    const double falloff = side > 0 ? kUpperLidFalloff : kLowerLidFalloff;
    return grid_y + side * fraction * opening * (1.0 - SmoothStep(0.0, falloff, distance));
  };
  double low = side > 0 ? L::kEyeY : q.y(), high = side > 0 ? q.y() : L::kEyeY;
  if (side * (q.y() - L::kEyeY) <= 0.0) return q;  // Relaxation moved it across the eye row.
  for (int iteration = 0; iteration < 60; ++iteration) {
    const double mid = 0.5 * (low + high);
    (warped(mid, 1.0) < q.y() ? low : high) = mid;
  }
  q.y() = warped(0.5 * (low + high), 1.0 - closure);
  return q;
}

Eigen::Vector3d FaceModel::Displacement(const Eigen::Vector3d& point, const Eigen::Vector2d& q,
                                        int mouth_side, const FaceIdentity& identity,
                                        const ExpressionWeights& expression) const {
  const double s = q.x(), y = q.y(), x = point.x();
  const double as = std::abs(s);
  const double eye = L::EyeCenterS();
  const Eigen::VectorXd& c = identity.coefficients;
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  // Identity: local shape changes (one standard deviation each).
  d.y() -= 2.5 * c[kNoseLength] * Gauss(s, y, 0, -20, 16, 12);
  d.x() += 0.12 * c[kNoseWidth] * x * Gauss(s, y, 0, -20, 22, 14);
  d.z() += 3.0 * c[kNoseProjection] * Gauss(s, y, 0, -15, 12, 13);
  d.z() += 1.5 * c[kNoseBridge] * Gauss(s, y, 0, 12, 8, 13);
  d.x() += 1.5 * c[kNoseDeviation] * Gauss(s, y, 0, -5, 14, 22);
  d.x() += 0.07 * c[kJawWidth] * x * SmoothStep(-20, -75, y);
  d.z() += 3.0 * c[kChinProjection] * Gauss(s, y, 0, -85, 22, 14);
  d.y() -= 3.0 * c[kChinHeight] * SmoothStep(-55, -95, y);
  d.z() += 2.0 * c[kBrowRidge] * (GaussPair(s, y, 28, 37, 18, 7) + 0.8 * Gauss(s, y, 0, 35, 10, 7));
  d.z() -= 3.5 * c[kForeheadSlope] * SmoothStep(40, 85, y);
  d.z() += 1.5 * c[kLipFullness] * (Gauss(s, y, 0, -44.5, 18, 4.5) + Gauss(s, y, 0, -55.5, 16, 5));
  d.x() += 0.08 * c[kMouthWidth] * x * Gauss(s, y, 0, L::kMouthY, 30, 12);
  d.x() += 2.5 * c[kEyeSpacing] * (Gauss(s, y, eye, 24, 18, 14) - Gauss(s, y, -eye, 24, 18, 14));
  d.z() -= 2.0 * c[kEyeDepth] * GaussPair(s, y, eye, 24, 14, 11);
  d.z() += 2.5 * c[kCheekFullness] * GaussPair(s, y, 40, -20, 18, 18);
  d.z() += 2.0 * c[kCheekbones] * GaussPair(s, y, 50, 8, 16, 12);

  // Expressions.
  if (const double w = Weight(expression, "jaw_open"); w > 0.0) {
    // Below the mouth line (sharp across the slit between the corners, soft beside the mouth).
    const double sharp = mouth_side < 0 ? 1.0 : (mouth_side > 0 ? 0.0 : 0.5);
    const double soft = SmoothStep(L::kMouthY + 8, L::kMouthY - 25, y);
    const double beside = SmoothStep(12, L::kMouthCornerS, as);
    const double mask = (1 - beside) * sharp + beside * soft;
    const double angle = w * kJawOpenDeg * M_PI / 180.0;
    const Eigen::Vector3d rotated =
        Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()) * (point - kJawPivot) + kJawPivot;
    d += mask * (rotated - point);
  }
  for (const int side : {1, -1}) {
    const double w = Weight(expression, side > 0 ? "smile_left" : "smile_right");
    if (w <= 0.0) continue;
    const double corner = Gauss(s, y, side * L::kMouthCornerS, L::kMouthY, 14, 12);
    const double cheek = Gauss(s, y, side * 35, -25, 18, 15);
    const double lid = Gauss(s, y, side * eye, 16, 12, 5);
    d += w * (corner * Eigen::Vector3d(side * 5.0, 6.0, -3.0) + cheek * Eigen::Vector3d(0, 2.0, 3.0) +
              lid * Eigen::Vector3d(0, 1.5, 0));
  }
  if (const double w = Weight(expression, "brow_raise"); w > 0.0) {
    const double lateral = 1.0 - SmoothStep(45, 70, as);
    const double lift = SmoothStep(30, 38, y) * (1.0 - 0.7 * SmoothStep(45, 85, y)) * lateral;
    const double band = SmoothStep(46, 52, y) * (1.0 - SmoothStep(70, 78, y)) *
                        (1.0 - SmoothStep(35, 55, as));
    const double wrinkles = 0.5 * (1.0 - std::cos(2 * M_PI * (y - 46) / 8.0));
    d += w * Eigen::Vector3d(0, 7.0 * lift, -0.25 * band * wrinkles);
  }
  if (const double w = Weight(expression, "frown"); w > 0.0) {
    const double left = Gauss(s, y, 25, 38, 16, 9), right = Gauss(s, y, -25, 38, 16, 9);
    d += w * Eigen::Vector3d(-3.0 * (left - right), -3.5 * GaussPair(s, y, 25, 38, 18, 9),
                             1.5 * Gauss(s, y, 0, 34, 8, 6) - 0.7 * GaussPair(s, y, 6, 34, 2, 6));
  }
  if (const double w = Weight(expression, "pucker"); w > 0.0) {
    const double mask = Gauss(s, y, 0, L::kMouthY, 22, 13);
    d += w * mask * Eigen::Vector3d(-0.35 * x, -0.15 * (y - L::kMouthY), 7.0);
  }
  if (const double w = Weight(expression, "cheek_puff"); w > 0.0) {
    const double left = Gauss(s, y, 40, -40, 18, 16), right = Gauss(s, y, -40, -40, 18, 16);
    d += w * Eigen::Vector3d(2.5 * (left - right), 0, 6.0 * (left + right));
  }
  return d;
}

Points FaceModel::Generate(const FaceIdentity& identity, const ExpressionWeights& expression) const {
  identity.Check();
  CheckExpressionWeights(expression, "expression");
  const double left_closure =
      std::min(1.0, Weight(expression, "blink") + Weight(expression, "blink_left"));
  const double right_closure =
      std::min(1.0, Weight(expression, "blink") + Weight(expression, "blink_right"));
  const int n = num_vertices();
  Points positions(n, 3);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d p = template_.positions.row(i).transpose();
    Eigen::Vector2d q = surface_coordinates_.row(i).transpose();
    if (left_closure > 0.0 || right_closure > 0.0) {
      // Closing lids slide over the surface; every other field then acts where they are now.
      const Eigen::Vector2d closed = WarpedCoordinates(i, left_closure, right_closure);
      if (closed != q) {
        q = closed;
        p = surface_.Evaluate(q.x(), q.y());
      }
    }
    positions.row(i) = (p + Displacement(p, q, mouth_side_[i], identity, expression)).transpose();
  }
  const Eigen::VectorXd& c = identity.coefficients;
  const Eigen::RowVector3d scale(1.0 + 0.045 * c[kFaceWidth], 1.0 + 0.045 * c[kFaceHeight],
                                 1.0 + 0.05 * c[kFaceDepth]);
  positions.array().rowwise() *= scale.array();
  return positions;
}

Mesh FaceModel::GenerateMesh(const FaceIdentity& identity, const ExpressionWeights& expression) const {
  Mesh mesh = template_;
  mesh.positions = Generate(identity, expression);
  return mesh;
}

FaceModel::Eyeballs FaceModel::GenerateEyeballs(const FaceIdentity& identity) const {
  identity.Check();
  const Eigen::VectorXd& c = identity.coefficients;
  const Eigen::Vector3d scale(1.0 + 0.045 * c[kFaceWidth], 1.0 + 0.045 * c[kFaceHeight],
                              1.0 + 0.05 * c[kFaceDepth]);
  auto centre = [&](double s) {
    const Eigen::Vector2d q(s, L::kEyeCenterY);
    const Eigen::Vector3d rest = surface_.Evaluate(q.x(), q.y()) -
                                 (L::kLidThickness + L::kEyeballRadius) * SurfaceNormal(surface_, q);
    return ((rest + Displacement(rest, q, 0, identity, {})).array() * scale.array()).matrix().eval();
  };
  Eyeballs eyeballs;
  eyeballs.left = centre(L::EyeCenterS());
  eyeballs.right = centre(-L::EyeCenterS());
  return eyeballs;
}

Mesh MakeFaceTemplate(const TemplateOptions& options, NamedLandmarks* landmarks) {
  FaceModel model(options);
  if (landmarks != nullptr) *landmarks = model.landmarks();
  return model.template_mesh();
}

}  // namespace facefit
