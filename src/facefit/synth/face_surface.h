#pragma once
// The analytic mean face of the synthetic face model: a smooth surface over a 2D domain of
// "surface coordinates" (s, y), both in millimetres.
//
//   y: height, equal to the 3D y coordinate (+y up; the eye line at y = 22, the mouth at -50).
//   s: horizontal position along the head's cross-section, close to arc length from the midline
//      (s = x near the front of the face; +s is the subject's left, +x).
//
// The surface is a superellipse-section head front (half-width a(y), depth c(y), exponent 2.6,
// so flatter than an ellipse across the front and turning back at the temples) plus smooth
// offsets along the horizontal section normal: brow ridge, eye sockets with closed lids over the
// eyeballs, nose (dorsum, tip, alae), cheeks, lips meeting on a mouth line, chin. Everything is
// built from Gaussians and C1 cubic Hermite profiles, so the surface is C1 everywhere (C-infinity
// away from the profile knots). The surface is defined on the whole domain, including inside the
// eye openings (the closed lids) so that closing an eye is a re-sampling of the same surface.
//
// 3D frame: millimetres, +z out of the face (toward a frontal viewer), +y up, x = subject's left.

#include <Eigen/Core>

namespace facefit {

// Anatomical layout constants of the mean face, in surface coordinates (mm).
struct FaceLayout {
  static constexpr double kTopY = 85.0;      // Template's upper boundary (forehead, near hairline).
  static constexpr double kBottomY = -105.0;  // Template's lower boundary (under the chin).
  static constexpr double kEyeY = 22.0;      // Row of the eye slits (where closed lids meet).
  static constexpr double kEyeInnerS = 17.0;  // |s| of the inner eye corners.
  static constexpr double kEyeOuterS = 46.0;  // |s| of the outer eye corners.
  static constexpr double kEyeCenterY = 23.5;  // Centre of the eyeball bulge.
  static constexpr double kMouthY = -50.0;     // Row of the mouth line.
  static constexpr double kMouthCornerS = 25.0;  // |s| of the mouth corners.
  static constexpr double kEyeballRadius = 12.0;  // Radius of the eyeballs behind the openings.
  // The eyeball surface sits this far behind the closed-lid surface (lid thickness).
  static constexpr double kLidThickness = 1.2;
  // Eye opening of the neutral face: height of the upper / lower lid margin above / below the
  // eye slit at the middle of the eye, tapering to zero at the corners.
  static constexpr double kUpperLidOpening = 7.0;
  static constexpr double kLowerLidOpening = 3.0;
  // Gap between the lips of the neutral face at the middle of the mouth (closed, relaxed lips).
  static constexpr double kRestLipGap = 0.6;

  // s of the middle of the left eye (+s side).
  static double EyeCenterS() { return 0.5 * (kEyeInnerS + kEyeOuterS); }
};

class FaceSurface {
 public:
  FaceSurface();

  // The 3D point (mm) at surface coordinates (s, y). Defined for any s with |s / c(y)| < pi/2
  // and any y (profiles are clamped beyond the template's range).
  Eigen::Vector3d Evaluate(double s, double y) const;

  // Half-extent in s of the template outline at height y (mm); the template covers
  // |s| <= OutlineHalfWidth(y) for y in [kBottomY, kTopY].
  double OutlineHalfWidth(double y) const;

  // Arc length (mm) along the base profile of the midline (without the nose, lips and other
  // offsets) from kBottomY to y; used to space template rows evenly.
  double ProfileArcLength(double y) const;
  // Inverse of ProfileArcLength.
  double HeightAtProfileArcLength(double arc_length) const;

 private:
  // Offset (mm) along the section normal of every facial feature at (s, y).
  double FeatureOffset(double s, double y) const;
  Eigen::VectorXd profile_heights_;  // Table of y for the arc-length inverse.
  Eigen::VectorXd profile_lengths_;  // Arc length at each table height.
};

}  // namespace facefit
