#pragma once
// A deterministic random source for synthetic data: std::mt19937_64 for the bits (its output is
// fixed by the C++ standard) and our own uniform / normal transforms, because the std::
// distributions may differ between library versions and the same seed must give the same bytes
// everywhere.

#include <Eigen/Core>
#include <cstdint>
#include <random>

namespace facefit {

class Random {
 public:
  // `stream` separates independent purposes drawn from one user seed (identity, pose, noise, ...),
  // so that changing how many numbers one purpose draws does not change the others.
  explicit Random(std::uint64_t seed, std::uint64_t stream = 0);

  // Uniform in [0, 1), 53 random bits.
  double Uniform();
  // Uniform in [low, high).
  double Uniform(double low, double high);
  // Uniform integer in [0, count); count > 0.
  int UniformInt(int count);
  // Standard normal by the Box-Muller transform (the second value of each pair is kept).
  double Normal();
  // Uniform direction on the unit sphere.
  Eigen::Vector3d UnitVector();

 private:
  std::mt19937_64 engine_;
  bool has_spare_normal_ = false;
  double spare_normal_ = 0.0;
};

// Well-mixed 64-bit hash (SplitMix64 finaliser), used to derive stream seeds.
std::uint64_t MixSeed(std::uint64_t value);

}  // namespace facefit
