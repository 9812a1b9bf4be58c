#pragma once
// Internal parts of Align (align.h): the template data every stage uses, a down-sampled point
// cloud of the scan for fast nearest-neighbour queries, the robust inlier score, and the global
// multi-hypothesis search behind init=global. Positions: template frame for the template, scan
// frame (and units) for the scan; poses are scan_from_template.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "facefit/geometry/closest_point.h"
#include "facefit/geometry/sim3.h"
#include "facefit/mesh/mesh.h"
#include "facefit/pipeline/align.h"

namespace facefit {

struct AlignTemplate {
  Points positions;            // #V by 3, template units.
  Points normals;              // #V by 3, unit (area-weighted vertex normals).
  std::vector<bool> boundary;  // #V: on a boundary edge.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double radius = 0.0;  // r_T: RMS distance of the vertices from the centroid (template units).
  // MeanFacing of the template (mesh/normals.h): where a face template looks, length in [0, 1].
  Eigen::Vector3d facing = Eigen::Vector3d::Zero();
};
// Throws InputError when the mesh has no triangles or all its vertices coincide.
AlignTemplate MakeAlignTemplate(const Mesh& template_mesh);

// `count` vertex indices of `points` spread by farthest-point sampling from a seeded random
// first vertex; all of them (in order) when count >= #points.
std::vector<int> FarthestPointSample(const Points& points, int count, std::uint64_t seed);

// Scan vertices thinned to one per cell of a voxel grid, with their vertex normals, in a k-d tree.
class ScanCloud {
 public:
  // `positions` and `normals` (#V by 3, scan frame) of the scan's vertices; voxel edge
  // `voxel_size` (scan units, > 0).
  ScanCloud(const Points& positions, const Points& normals, double voxel_size);
  ~ScanCloud();
  ScanCloud(const ScanCloud&) = delete;
  ScanCloud& operator=(const ScanCloud&) = delete;

  // Index of the nearest cloud point within `radius` (and its squared distance), or -1 when no
  // cloud point is that close. The bound makes queries far from the cloud (a bad hypothesis)
  // cheap.
  int NearestWithin(const Eigen::Vector3d& query, double radius, double* squared_distance) const;

  const Points& positions() const { return positions_; }  // #C by 3.
  const Points& normals() const { return normals_; }      // #C by 3, unit.
  double voxel_size() const { return voxel_size_; }
  int size() const { return static_cast<int>(positions_.rows()); }

 private:
  struct Tree;
  Points positions_;
  Points normals_;
  double voxel_size_;
  std::unique_ptr<Tree> tree_;
};

// Fraction of the template vertices `sample` that, moved by `scan_from_template`, have a cloud
// point within tau * h (h = scale * r_T; plus half a voxel for the thinning) whose normal agrees
// with theirs within 60 degrees. Scale-aware, so a template shrinking onto part of the scan does
// not gain by it, unlike an RMS.
double InlierFraction(const AlignTemplate& tmpl, const std::vector<int>& sample,
                      const ScanCloud& cloud, const Sim3& scan_from_template, double tau);

struct GlobalSearchResult {
  Sim3 scan_from_template;
  double score = 0.0;   // InlierFraction of the winner at the final tau.
  int hypotheses = 0;   // Starting poses scored.
};

// The base orientations of the search besides the identity: none when the template or the scan
// (MeanFacing `scan_facing`, scan frame) is not one-sided (facing shorter than 0.3) or when the
// two facings differ by at most `max_rotation_deg`; else the rotations taking the template's
// facing onto the scan's at six rolls about it, 60 degrees apart (the search's rings of
// 20-degree turns fill the rolls between). A range scan is seen from the side the face looks
// to, so a scan in a camera's frame (looking down -z, y down, the face turned any way) is
// found without a prior on its frame.
std::vector<Eigen::Matrix3d> FacingBases(const Eigen::Vector3d& template_facing,
                                         const Eigen::Vector3d& scan_facing,
                                         double max_rotation_deg);

// The multi-hypothesis search of init=global (see align.cc's file comment for the stages).
// `centroid_start` is eq. 3's pose (its scale seeds the scale hypotheses); `scan_facing` the
// scan's MeanFacing (scan frame), for FacingBases.
GlobalSearchResult GlobalSearch(const AlignTemplate& tmpl, const ScanCloud& cloud,
                                const Sim3& centroid_start, const Eigen::Vector3d& scan_facing,
                                const SicpOptions& options);

}  // namespace facefit
