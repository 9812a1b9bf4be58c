#include "facefit/synth/face_surface.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>

#include "facefit/synth/smooth_functions.h"

namespace facefit {
namespace {

using synth_internal::Gauss;
using synth_internal::GaussPair;
using synth_internal::SmoothProfile;
using synth_internal::SmoothStep;

// The head's vertical axis sits this far behind the z = 0 plane; the front of the midline base
// section is at z = Depth(y) - kAxisZ.
constexpr double kAxisZ = 95.0;
// Superellipse exponent of the horizontal sections (2 = ellipse; larger = flatter front).
constexpr double kSectionExponent = 2.6;
// Step of the arc-length table (mm).
constexpr double kProfileStep = 0.05;

// Half-width of the horizontal head section at height y (mm).
const SmoothProfile& HalfWidth() {
  static const SmoothProfile profile{{-115, 22}, {-105, 28}, {-95, 37}, {-85, 45}, {-70, 55},
                                     {-50, 63},  {-30, 69},  {-10, 73}, {10, 75},  {25, 74},
                                     {40, 73},   {55, 72},   {70, 70},  {85, 66},  {100, 62}};
  return profile;
}

// Distance from the axis to the front of the section at height y (mm).
const SmoothProfile& Depth() {
  static const SmoothProfile profile{{-115, 52}, {-105, 67}, {-95, 81}, {-85, 88}, {-70, 91.5},
                                     {-50, 94},  {-30, 95},  {-10, 95}, {10, 95},  {25, 95},
                                     {40, 94},   {55, 91.5}, {70, 87},  {85, 80},  {100, 72}};
  return profile;
}

const SmoothProfile& Outline() {
  static const SmoothProfile profile{{-105, 22}, {-100, 30}, {-90, 44}, {-75, 58}, {-60, 70},
                                     {-40, 80},  {-20, 86},  {0, 90},   {20, 90},  {40, 84},
                                     {60, 74},   {75, 63},   {85, 52}};
  return profile;
}

// Height of the nose above the face along the midline, by y.
const SmoothProfile& NoseProjection() {
  static const SmoothProfile profile{{-36, 0},  {-33, 1.5}, {-30, 5}, {-27, 14}, {-23, 23},
                                     {-18, 27}, {-14, 26},  {-5, 19}, {5, 12},   {15, 6.5},
                                     {21, 3.5}, {26, 1.5},  {31, 0.5}, {36, 0}};
  return profile;
}

// Lateral Gaussian radius of the nose, by y.
const SmoothProfile& NoseWidth() {
  static const SmoothProfile profile{{-33, 13}, {-25, 12}, {-16, 10}, {-5, 8.5},
                                     {10, 7.5}, {25, 7},   {36, 7}};
  return profile;
}

// Distance from (s, y) to the segment a-b in surface coordinates.
double SegmentDistance(double s, double y, double as, double ay, double bs, double by) {
  const double ds = bs - as, dy = by - ay;
  const double t = std::clamp(((s - as) * ds + (y - ay) * dy) / (ds * ds + dy * dy), 0.0, 1.0);
  return std::hypot(s - as - t * ds, y - ay - t * dy);
}

// Superellipse section radius at angle theta from the front.
double SectionRadius(double theta, double half_width, double depth) {
  const double a = std::pow(std::abs(std::sin(theta)) / half_width, kSectionExponent);
  const double c = std::pow(std::abs(std::cos(theta)) / depth, kSectionExponent);
  return std::pow(a + c, -1.0 / kSectionExponent);
}

}  // namespace

FaceSurface::FaceSurface() {
  const double low = FaceLayout::kBottomY - 10.0, high = FaceLayout::kTopY + 10.0;
  const int n = static_cast<int>(std::ceil((high - low) / kProfileStep)) + 1;
  profile_heights_.resize(n);
  profile_lengths_.resize(n);
  double length = 0.0;
  for (int k = 0; k < n; ++k) {
    const double y = low + k * kProfileStep;
    if (k > 0) {
      const double dz = Depth()(y) - Depth()(y - kProfileStep);
      length += std::hypot(kProfileStep, dz);
    }
    profile_heights_[k] = y;
    profile_lengths_[k] = length;
  }
  // Zero arc length at the template's lower boundary.
  const double offset = ProfileArcLength(FaceLayout::kBottomY);
  profile_lengths_.array() -= offset;
}

double FaceSurface::ProfileArcLength(double y) const {
  const double f = (y - profile_heights_[0]) / kProfileStep;
  const int k = std::clamp(static_cast<int>(std::floor(f)), 0,
                           static_cast<int>(profile_heights_.size()) - 2);
  const double t = f - k;
  return (1 - t) * profile_lengths_[k] + t * profile_lengths_[k + 1];
}

double FaceSurface::HeightAtProfileArcLength(double arc_length) const {
  const double* begin = profile_lengths_.data();
  const double* end = begin + profile_lengths_.size();
  const int k = std::clamp(static_cast<int>(std::upper_bound(begin, end, arc_length) - begin) - 1,
                           0, static_cast<int>(profile_lengths_.size()) - 2);
  const double t = (arc_length - profile_lengths_[k]) / (profile_lengths_[k + 1] - profile_lengths_[k]);
  return profile_heights_[k] + t * kProfileStep;
}

double FaceSurface::OutlineHalfWidth(double y) const { return Outline()(y); }

double FaceSurface::FeatureOffset(double s, double y) const {
  const double eye = FaceLayout::EyeCenterS();
  const double as = std::abs(s);
  double h = 0.0;
  // Forehead: frontal eminences; brow ridges and the glabella between them; temples.
  h += 1.5 * GaussPair(s, y, 24, 62, 20, 16);
  h += 5.0 * GaussPair(s, y, 28, 37.5, 17, 6.5);
  h += 4.0 * Gauss(s, y, 0, 37, 10, 7);
  h -= 3.0 * GaussPair(s, y, 64, 45, 12, 18);
  // Orbits, the eyeballs under closed lids, the upper lid crease, the tear troughs.
  h -= 10.5 * GaussPair(s, y, eye, 24, 16, 12);
  h += 6.5 * GaussPair(s, y, eye, FaceLayout::kEyeCenterY - 0.5, 11.5, 8.5);
  h -= 1.2 * GaussPair(s, y, eye, 31, 11, 1.8);
  h -= 1.2 * GaussPair(s, y, eye - 3, 14, 12, 3);
  // Nose: dorsum and tip along the midline, the tip bulb, alae and alar creases.
  const double nose_width = NoseWidth()(y);
  h += NoseProjection()(y) * std::exp(-(s * s) / (nose_width * nose_width));
  h += 2.5 * Gauss(s, y, 0, -17, 6, 5);
  h += 6.0 * GaussPair(s, y, 15, -25, 6, 5.5);
  h -= 2.5 * GaussPair(s, y, 20, -22.5, 2.8, 6);
  // Philtrum groove and its ridges.
  h -= 0.8 * Gauss(s, y, 0, -38, 2.5, 5);
  h += 0.6 * GaussPair(s, y, 5, -38, 2, 5);
  // Dental arch, upper and lower lips, the line where they meet, mouth corners.
  h += 7.0 * Gauss(s, y, 0, -52, 30, 22);
  h += 3.5 * Gauss(s, y, 0, -44.5, 19, 3.6);
  h += 0.5 * Gauss(s, y, 0, -41, 16, 1.2);
  h += 4.0 * Gauss(s, y, 0, -55.5, 17, 4.2);
  h -= 2.0 * Gauss(s, y, 0, FaceLayout::kMouthY, 27, 1.3);
  h -= 2.0 * GaussPair(s, y, FaceLayout::kMouthCornerS + 1, FaceLayout::kMouthY, 4, 4);
  // Mentolabial sulcus and chin.
  h -= 3.0 * Gauss(s, y, 0, -66, 17, 4);
  h += 10.0 * Gauss(s, y, 0, -84, 18, 11);
  // Cheekbones, malar fat, the hollow below the cheekbone.
  h += 6.0 * GaussPair(s, y, 50, 8, 17, 12);
  h += 3.0 * GaussPair(s, y, 35, -15, 15, 15);
  h -= 2.0 * GaussPair(s, y, 54, -42, 12, 14);
  // Nasolabial folds from the alae to beside the mouth corners.
  const double fold = SegmentDistance(as, y, 19, -27, 31, -56);
  h -= 0.6 * std::exp(-(fold * fold) / (4.0 * 4.0)) * SmoothStep(-62, -52, y);
  return h;
}

Eigen::Vector3d FaceSurface::Evaluate(double s, double y) const {
  const double a = HalfWidth()(y), c = Depth()(y);
  const double theta = s / c;
  const double r = SectionRadius(theta, a, c);
  // Outward normal of the section curve (x, z) = r(theta) (sin theta, cos theta).
  constexpr double kDelta = 1e-6;
  const double dr = (SectionRadius(theta + kDelta, a, c) - SectionRadius(theta - kDelta, a, c)) /
                    (2 * kDelta);
  const double tx = dr * std::sin(theta) + r * std::cos(theta);
  const double tz = dr * std::cos(theta) - r * std::sin(theta);
  const double norm = std::hypot(tx, tz);
  const double nx = -tz / norm, nz = tx / norm;
  const double h = FeatureOffset(s, y);
  return Eigen::Vector3d(r * std::sin(theta) + h * nx, y, r * std::cos(theta) - kAxisZ + h * nz);
}

}  // namespace facefit
