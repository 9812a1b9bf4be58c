#include "facefit/synth/skin_texture.h"

#include <algorithm>
#include <cmath>

#include "facefit/synth/face_surface.h"
#include "facefit/synth/smooth_functions.h"
#include "facefit/util/errors.h"

namespace facefit {
namespace {

using synth_internal::Gauss;
using synth_internal::GaussPair;
using synth_internal::SmoothStep;
using L = FaceLayout;

double LatticeValue(std::int64_t i, std::int64_t j, std::uint64_t seed) {
  const std::uint64_t h = MixSeed(MixSeed(seed) ^ MixSeed(static_cast<std::uint64_t>(i) * 0x9E3779B1ull) ^
                                  static_cast<std::uint64_t>(j) * 0x85EBCA77C2B2AE63ull);
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

Eigen::Vector3d Mix(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double t) {
  return a + std::clamp(t, 0.0, 1.0) * (b - a);
}

}  // namespace

FaceColorMode ParseFaceColorMode(const std::string& name, const std::string& where) {
  if (name == "skin") return FaceColorMode::kSkin;
  if (name == "checker") return FaceColorMode::kChecker;
  ThrowExpected(where, "a colour mode (skin|checker)", "'" + name + "'");
}

std::string FaceColorModeName(FaceColorMode mode) {
  return mode == FaceColorMode::kSkin ? "skin" : "checker";
}

SkinParameters RandomSkin(Random* random) {
  SkinParameters skin;
  // Tones between a light and a dark reference albedo.
  const Eigen::Vector3d light(0.88, 0.70, 0.60), dark(0.42, 0.28, 0.20);
  skin.tone = Mix(light, dark, std::pow(random->Uniform(), 1.5));
  const Eigen::Vector3d blond(0.62, 0.50, 0.30), black(0.08, 0.06, 0.05);
  skin.hair = Mix(blond, black, std::sqrt(random->Uniform()));
  skin.lips = Mix(skin.tone.cwiseProduct(Eigen::Vector3d(0.95, 0.55, 0.58)),
                  Eigen::Vector3d(0.70, 0.30, 0.32), random->Uniform(0.2, 0.8));
  skin.pattern_seed = static_cast<std::uint64_t>(random->UniformInt(1 << 30));
  return skin;
}

double ValueNoise(double x, double y, std::uint64_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto i = static_cast<std::int64_t>(fx), j = static_cast<std::int64_t>(fy);
  const double tx = x - fx, ty = y - fy;
  const double sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
  const double a = LatticeValue(i, j, seed), b = LatticeValue(i + 1, j, seed);
  const double c = LatticeValue(i, j + 1, seed), d = LatticeValue(i + 1, j + 1, seed);
  return (a + (b - a) * sx) + ((c + (d - c) * sx) - (a + (b - a) * sx)) * sy;
}

Eigen::Vector3d SkinColor(const Eigen::Vector2d& surface_coordinates, const SkinParameters& skin) {
  const double s = surface_coordinates.x(), y = surface_coordinates.y();
  const double as = std::abs(s);
  const double eye = L::EyeCenterS();
  Eigen::Vector3d color = skin.tone;
  // Mottling at two scales (a few percent of brightness).
  const double mottle = 0.6 * ValueNoise(s / 9.0, y / 9.0, skin.pattern_seed) +
                        0.4 * ValueNoise(s / 2.5, y / 2.5, skin.pattern_seed + 1);
  color *= 0.94 + 0.10 * mottle;
  // Warmer, redder cheeks and nose.
  const double flush = 0.5 * GaussPair(s, y, 40, -10, 16, 14) + 0.4 * Gauss(s, y, 0, -15, 9, 12);
  color = Mix(color, color.cwiseProduct(Eigen::Vector3d(1.05, 0.86, 0.86)), flush);
  // Eyebrows: an arch above each eye, denser medially, with hair-like streaks.
  const double arch_y = 38.0 + 3.0 * std::exp(-((as - 30) * (as - 30)) / (12.0 * 12.0));
  const double brow = SmoothStep(12, 16, as) * (1.0 - SmoothStep(46, 52, as)) *
                      std::exp(-((y - arch_y) * (y - arch_y)) / (2.6 * 2.6));
  const double streaks = 0.6 + 0.4 * ValueNoise(s / 0.7, y / 3.0, skin.pattern_seed + 2);
  color = Mix(color, skin.hair, 0.85 * brow * streaks);
  // Lash lines along the eye opening (the row of the eye slits) and darker lid creases.
  const double lash = GaussPair(s, y, eye, L::kEyeY + 5.5, 12, 2.2) +
                      0.6 * GaussPair(s, y, eye, L::kEyeY - 2.0, 12, 1.2);
  color = Mix(color, skin.hair * 0.6, 0.5 * lash);
  color = Mix(color, color * 0.85, GaussPair(s, y, eye, 31, 11, 1.5));
  // Lips: the vermilion between a Cupid's-bow upper border and a rounded lower border, both
  // meeting the mouth line at the corners; a darker line where the lips meet.
  const double t = std::min(1.0, as / (L::kMouthCornerS + 1.0));
  const double upper_border = L::kMouthY + 9.0 * (1.0 - t * t) - 1.0 * std::exp(-(s * s) / 9.0);
  const double lower_border = L::kMouthY - 9.5 * (1.0 - t * t);
  const double upper = SmoothStep(upper_border + 0.6, upper_border - 0.6, y) * SmoothStep(L::kMouthY - 0.5, L::kMouthY + 0.5, y);
  const double lower = SmoothStep(L::kMouthY + 0.5, L::kMouthY - 0.5, y) * SmoothStep(lower_border - 0.6, lower_border + 0.6, y);
  const double inside = 1.0 - SmoothStep(L::kMouthCornerS - 1.0, L::kMouthCornerS + 1.5, as);
  color = Mix(color, skin.lips, 0.9 * (upper + lower) * inside);
  color = Mix(color, skin.lips * 0.35, 0.8 * inside * std::exp(-((y - L::kMouthY) * (y - L::kMouthY)) / 0.64));
  // Nostrils: dark under the nose tip beside the midline.
  color = Mix(color, skin.tone * 0.25, 0.9 * GaussPair(s, y, 7.5, -30, 3.5, 2.0));
  return color.cwiseMax(0.0).cwiseMin(1.0);
}

Eigen::Vector3d CheckerColor(const Eigen::Vector2d& uv, int squares) {
  const auto i = static_cast<std::int64_t>(std::floor(uv.x() * squares));
  const auto j = static_cast<std::int64_t>(std::floor(uv.y() * squares));
  const double tint = 0.15 * static_cast<double>(((i % squares) + squares) % squares) / squares;
  const bool white = ((i + j) % 2 + 2) % 2 == 0;
  return white ? Eigen::Vector3d(0.95, 0.95 - tint, 0.95 - 2 * tint)
               : Eigen::Vector3d(0.05 + tint, 0.05, 0.05);
}

Image RenderUvTexture(const ColorFunction& color, int size) {
  Image image(size, size, 3, 0);
  for (int row = 0; row < size; ++row) {
    for (int col = 0; col < size; ++col) {
      const Eigen::Vector3d rgb = color(Eigen::Vector2d((col + 0.5) / size, 1.0 - (row + 0.5) / size));
      std::uint8_t* texel = image.at(col, row);
      for (int c = 0; c < 3; ++c) {
        texel[c] = static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(rgb[c], 0.0, 1.0)));
      }
    }
  }
  return image;
}

}  // namespace facefit
