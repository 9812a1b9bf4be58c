#pragma once
// Closest-point pairs between moved template vertices and a scan surface, with the rejection
// rules of method.md section 2: normals, scan boundary, template boundary, distance, trimming.
// All positions are in the scan's frame and units.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "facefit/geometry/closest_point.h"
#include "facefit/mesh/mesh.h"

namespace facefit {

struct PairOptions {
  // Reject when the angle between query and scan normals is more than this (degrees, 0..180];
  // 180 disables the test. Default 60 (method.md: the paper's "greater than" is a slip).
  double max_normal_angle_deg = 60.0;
  // Reject pairs whose closest point lies on the scan's boundary. Default true.
  bool reject_scan_boundary = true;
  // Reject queries flagged as template boundary vertices. Default false.
  bool reject_template_boundary = false;
  // Reject pairs farther than this, in scan units; 0 disables. Default 0.
  double max_distance = 0.0;
  // Reject pairs farther than this multiple of the median distance of the pairs that survived
  // the rules above; 0 disables. Default 0.
  double max_distance_median_multiple = 0.0;
  // After all rules, also reject this fraction [0, 1) of the accepted pairs, farthest first.
  // Default 0.
  double trim_fraction = 0.0;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
};

enum class PairStatus : std::uint8_t {
  kAccepted,
  kNormalAngle,
  kScanBoundary,
  kTemplateBoundary,
  kDistance,
  kTrimmed,
};

// "accepted", "normal_angle", "scan_boundary", "template_boundary", "distance", "trimmed".
std::string PairStatusName(PairStatus status);
// The status named `name`; false for any other text.
bool ParsePairStatus(const std::string& name, PairStatus* status);

// One entry per query point (rejected pairs stay, with weight 0), so index i is query i.
struct Pairs {
  Points target;                    // #Q by 3: closest point c_i on the scan surface.
  Points target_normal;             // #Q by 3: unit scan normal at c_i.
  Eigen::VectorXd distance;         // #Q: |q_i - c_i|.
  std::vector<int> triangle;        // #Q: the scan triangle c_i lies on.
  Eigen::VectorXd weight;           // #Q: 1 accepted, 0 rejected.
  std::vector<PairStatus> status;   // #Q.

  int size() const { return static_cast<int>(weight.size()); }
  int NumAccepted() const;
  // Root mean square distance over accepted pairs (0 when none).
  double AcceptedRms() const;
};

// Pairs every row of `query_points` with its closest point on `scan`. `query_normals` (#Q by 3,
// unit) may be empty, which disables the normal test; `query_on_boundary` (#Q) may be empty,
// which disables the template-boundary test. `nearby` (may be null) keeps what this search
// learnt for the next one when the same queries will have moved a little; it only speeds the
// search up (SurfaceIndex::ClosestAll).
Pairs FindPairs(const Points& query_points, const Points& query_normals,
                const std::vector<bool>& query_on_boundary, const SurfaceIndex& scan,
                const PairOptions& options, NearbyTriangles* nearby = nullptr);

}  // namespace facefit
