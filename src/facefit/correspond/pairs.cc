#include "facefit/correspond/pairs.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>

#include "facefit/util/errors.h"

namespace facefit {
namespace {

bool IsNonNegativeFinite(double value) { return value >= 0.0 && std::isfinite(value); }

double Median(std::vector<double> values) {
  CHECK(!values.empty());
  const size_t middle = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + middle, values.end());
  return values[middle];
}

}  // namespace

void PairOptions::Check() const {
  if (!(max_normal_angle_deg > 0.0 && max_normal_angle_deg <= 180.0)) {
    ThrowExpected("PairOptions.max_normal_angle_deg", "a value in (0, 180] degrees",
                  std::to_string(max_normal_angle_deg));
  }
  if (!IsNonNegativeFinite(max_distance)) {
    ThrowExpected("PairOptions.max_distance", ">= 0 (0 disables)", std::to_string(max_distance));
  }
  if (!IsNonNegativeFinite(max_distance_median_multiple)) {
    ThrowExpected("PairOptions.max_distance_median_multiple", ">= 0 (0 disables)",
                  std::to_string(max_distance_median_multiple));
  }
  if (!(trim_fraction >= 0.0 && trim_fraction < 1.0)) {
    ThrowExpected("PairOptions.trim_fraction", "a value in [0, 1)", std::to_string(trim_fraction));
  }
}

std::string PairStatusName(PairStatus status) {
  switch (status) {
    case PairStatus::kAccepted:
      return "accepted";
    case PairStatus::kNormalAngle:
      return "normal_angle";
    case PairStatus::kScanBoundary:
      return "scan_boundary";
    case PairStatus::kTemplateBoundary:
      return "template_boundary";
    case PairStatus::kDistance:
      return "distance";
    case PairStatus::kTrimmed:
      return "trimmed";
  }
  return "accepted";
}

bool ParsePairStatus(const std::string& name, PairStatus* status) {
  for (PairStatus candidate :
       {PairStatus::kAccepted, PairStatus::kNormalAngle, PairStatus::kScanBoundary,
        PairStatus::kTemplateBoundary, PairStatus::kDistance, PairStatus::kTrimmed}) {
    if (PairStatusName(candidate) == name) {
      *status = candidate;
      return true;
    }
  }
  return false;
}

int Pairs::NumAccepted() const { return static_cast<int>((weight.array() > 0.0).count()); }

double Pairs::AcceptedRms() const {
  double sum = 0.0;
  int count = 0;
  for (int i = 0; i < size(); ++i) {
    if (weight(i) > 0.0) {
      sum += distance(i) * distance(i);
      ++count;
    }
  }
  return count > 0 ? std::sqrt(sum / count) : 0.0;
}

Pairs FindPairs(const Points& query_points, const Points& query_normals,
                const std::vector<bool>& query_on_boundary, const SurfaceIndex& scan,
                const PairOptions& options, NearbyTriangles* nearby) {
  options.Check();
  const int n = static_cast<int>(query_points.rows());
  CHECK(query_normals.rows() == 0 || query_normals.rows() == n);
  CHECK(query_on_boundary.empty() || static_cast<int>(query_on_boundary.size()) == n);

  const std::vector<SurfacePoint> closest =
      nearby != nullptr ? scan.ClosestAll(query_points, nearby) : scan.ClosestAll(query_points);
  Pairs pairs;
  pairs.target.resize(n, 3);
  pairs.target_normal.resize(n, 3);
  pairs.distance.resize(n);
  pairs.triangle.resize(n);
  pairs.weight = Eigen::VectorXd::Ones(n);
  pairs.status.assign(n, PairStatus::kAccepted);

  const bool test_normals = query_normals.rows() == n && options.max_normal_angle_deg < 180.0;
  const double min_cosine = std::cos(options.max_normal_angle_deg * M_PI / 180.0);
  auto reject = [&](int i, PairStatus status) {
    pairs.weight(i) = 0.0;
    pairs.status[i] = status;
  };
  for (int i = 0; i < n; ++i) {
    const SurfacePoint& c = closest[i];
    pairs.target.row(i) = c.point.transpose();
    pairs.target_normal.row(i) = c.normal.transpose();
    pairs.distance(i) = c.distance;
    pairs.triangle[i] = c.triangle;
    if (options.reject_template_boundary && !query_on_boundary.empty() && query_on_boundary[i]) {
      reject(i, PairStatus::kTemplateBoundary);
    } else if (options.reject_scan_boundary && c.on_boundary) {
      reject(i, PairStatus::kScanBoundary);
    } else if (test_normals && query_normals.row(i).squaredNorm() > 0.0 &&
               c.normal.squaredNorm() > 0.0 &&
               query_normals.row(i).dot(c.normal.transpose()) < min_cosine) {
      // A zero normal (degenerate triangles) cannot be judged; it passes.
      reject(i, PairStatus::kNormalAngle);
    } else if (options.max_distance > 0.0 && c.distance > options.max_distance) {
      reject(i, PairStatus::kDistance);
    }
  }

  if (options.max_distance_median_multiple > 0.0) {
    std::vector<double> accepted;
    for (int i = 0; i < n; ++i) {
      if (pairs.weight(i) > 0.0) accepted.push_back(pairs.distance(i));
    }
    if (!accepted.empty()) {
      const double limit = options.max_distance_median_multiple * Median(accepted);
      for (int i = 0; i < n; ++i) {
        if (pairs.weight(i) > 0.0 && pairs.distance(i) > limit) reject(i, PairStatus::kDistance);
      }
    }
  }

  if (options.trim_fraction > 0.0) {
    std::vector<int> accepted;
    for (int i = 0; i < n; ++i) {
      if (pairs.weight(i) > 0.0) accepted.push_back(i);
    }
    const size_t num_trimmed =
        static_cast<size_t>(std::floor(options.trim_fraction * accepted.size()));
    if (num_trimmed > 0) {
      // Farthest first; ties broken by index so the result does not depend on the sort.
      auto farther = [&](int a, int b) {
        return pairs.distance(a) != pairs.distance(b) ? pairs.distance(a) > pairs.distance(b)
                                                      : a < b;
      };
      std::nth_element(accepted.begin(), accepted.begin() + (num_trimmed - 1), accepted.end(),
                       farther);
      for (size_t k = 0; k < num_trimmed; ++k) reject(accepted[k], PairStatus::kTrimmed);
    }
  }
  return pairs;
}

}  // namespace facefit
