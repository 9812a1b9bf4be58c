#include "facefit/synth/random.h"

#include <glog/logging.h>

#include <cmath>

namespace facefit {

std::uint64_t MixSeed(std::uint64_t value) {
  value += 0x9E3779B97F4A7C15ull;
  value = (value ^ (value >> 30)) * 0xBF58476D1CE4E5B9ull;
  value = (value ^ (value >> 27)) * 0x94D049BB133111EBull;
  return value ^ (value >> 31);
}

Random::Random(std::uint64_t seed, std::uint64_t stream)
    : engine_(MixSeed(MixSeed(seed) ^ MixSeed(stream + 0x5851F42D4C957F2Dull))) {}

double Random::Uniform() {
  return static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0);
}

double Random::Uniform(double low, double high) { return low + (high - low) * Uniform(); }

int Random::UniformInt(int count) {
  CHECK_GT(count, 0);
  return std::min(count - 1, static_cast<int>(Uniform() * count));
}

double Random::Normal() {
  if (has_spare_normal_) {
    has_spare_normal_ = false;
    return spare_normal_;
  }
  // 1 - Uniform() lies in (0, 1], so the logarithm is finite.
  const double radius = std::sqrt(-2.0 * std::log(1.0 - Uniform()));
  const double angle = 2.0 * M_PI * Uniform();
  spare_normal_ = radius * std::sin(angle);
  has_spare_normal_ = true;
  return radius * std::cos(angle);
}

Eigen::Vector3d Random::UnitVector() {
  const double z = Uniform(-1.0, 1.0);
  const double angle = 2.0 * M_PI * Uniform();
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  return Eigen::Vector3d(r * std::cos(angle), r * std::sin(angle), z);
}

}  // namespace facefit
