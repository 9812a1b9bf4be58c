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

// The multi-hypothesis search of init=global (see align.cc's file comment for the stages).
// `centroid_start` is eq. 3's pose (its scale seeds the scale hypotheses).
GlobalSearchResult GlobalSearch(const AlignTemplate& tmpl, const ScanCloud& cloud,
                                const Sim3& centroid_start, const SicpOptions& options);

}  // namespace facefit
