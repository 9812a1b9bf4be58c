#pragma once
// Procedural colours of synthetic scans: skin laid out on the face model's surface coordinates
// (darker eyebrows, red lips, pinker cheeks and nose, darker nostrils and lid lines, mottling),
// a checkerboard for checking texture transfer, and smooth value noise for distractors.
// Colours are RGB in [0, 1] (unlit albedo).

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "facefit/io/image.h"
#include "facefit/synth/random.h"
#include "facefit/synth/scanner.h"

namespace facefit {

// How a case colours the face.
enum class FaceColorMode {
  kSkin,     // SkinColor on the face's surface coordinates.
  kChecker,  // CheckerColor on the face's UVs.
};
// "skin" or "checker"; throws InputError naming `where` for anything else.
FaceColorMode ParseFaceColorMode(const std::string& name, const std::string& where);
std::string FaceColorModeName(FaceColorMode mode);

struct SkinParameters {
  // Base skin albedo. Default a light-medium tone.
  Eigen::Vector3d tone = Eigen::Vector3d(0.80, 0.62, 0.52);
  // Hair and eyebrow albedo. Default dark brown.
  Eigen::Vector3d hair = Eigen::Vector3d(0.22, 0.15, 0.10);
  // Lip albedo. Default a muted red.
  Eigen::Vector3d lips = Eigen::Vector3d(0.72, 0.36, 0.36);
  // Seed of the mottling noise pattern. Default 0.
  std::uint64_t pattern_seed = 0;
};

// A random plausible skin: tone from light to dark, hair from blond to black, lip redness.
SkinParameters RandomSkin(Random* random);

// Skin colour at surface coordinates (s, y) of the face model (mm; face_surface.h). Also usable
// for any face put in the same frame (nose tip near (0, -19), mouth line at y = -50).
Eigen::Vector3d SkinColor(const Eigen::Vector2d& surface_coordinates, const SkinParameters& skin);

// Alternating black and white squares, `squares` per unit of u and v (UVs in [0, 1]), with a
// grey tint per square column so that mirrored mistakes show. Default 16 squares.
Eigen::Vector3d CheckerColor(const Eigen::Vector2d& uv, int squares = 16);

// Smooth value noise in [0, 1]: bicubic-smoothed random values on a unit lattice.
double ValueNoise(double x, double y, std::uint64_t seed);

// An image of `color` over the UV square: texel (col, row) at u = (col + 0.5) / size,
// v = 1 - (row + 0.5) / size (rows from the top, v up). size by size, RGB.
Image RenderUvTexture(const ColorFunction& color, int size);

}  // namespace facefit
