#include "facefit/pipeline/align_search.h"

#include <glog/logging.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <nanoflann.hpp>
#include <numeric>
#include <random>
#include <unordered_map>

#include "facefit/mesh/normals.h"
#include "facefit/mesh/topology.h"
#include "facefit/util/errors.h"
#include "facefit/util/parallel.h"
#include "facefit/util/stopwatch.h"
#include "solvers/closed_form/umeyama.h"

namespace facefit {
namespace {

// Cosine of the largest normal angle a pair may have in the search (60 degrees, method.md).
constexpr double kMinNormalCosine = 0.5;

}  // namespace

AlignTemplate MakeAlignTemplate(const Mesh& template_mesh) {
  if (template_mesh.num_triangles() == 0) {
    ThrowExpected("template", "a mesh with triangles",
                  std::to_string(template_mesh.num_vertices()) + " vertices and no triangles");
  }
  AlignTemplate tmpl;
  tmpl.positions = template_mesh.positions;
  tmpl.normals = VertexNormals(template_mesh.positions, template_mesh.triangles);
  tmpl.boundary = BoundaryVertexFlags(template_mesh.triangles, template_mesh.num_vertices());
  tmpl.centroid = tmpl.positions.colwise().mean().transpose();
  tmpl.facing = MeanFacing(tmpl.positions, template_mesh.triangles);
  tmpl.radius = std::sqrt(
      (tmpl.positions.rowwise() - tmpl.centroid.transpose()).rowwise().squaredNorm().mean());
  if (!(tmpl.radius > 0.0) || !std::isfinite(tmpl.radius)) {
    ThrowExpected("template", "vertices spread in space", "all vertices at one point");
  }
  // Collinear or coincident vertices span no surface: no normals, nothing to align. The bound is
  // relative to the template's squared size, so it holds in any unit.
  constexpr double kMinAreaOverSquaredRadius = 1e-9;
  if (!(FaceAreas(tmpl.positions, template_mesh.triangles).sum() >
        kMinAreaOverSquaredRadius * tmpl.radius * tmpl.radius)) {
    ThrowExpected("template", "triangles spanning a surface",
                  "only degenerate (zero-area) triangles, e.g. all vertices on one line");
  }
  return tmpl;
}

std::vector<int> FarthestPointSample(const Points& points, int count, std::uint64_t seed) {
  const int n = static_cast<int>(points.rows());
  std::vector<int> sample;
  if (count >= n) {
    sample.resize(n);
    std::iota(sample.begin(), sample.end(), 0);
    return sample;
  }
  std::mt19937_64 rng(seed);
  sample.push_back(static_cast<int>(rng() % static_cast<std::uint64_t>(n)));
  Eigen::VectorXd nearest = (points.rowwise() - points.row(sample[0])).rowwise().squaredNorm();
  while (static_cast<int>(sample.size()) < count) {
    int farthest = 0;
    nearest.maxCoeff(&farthest);
    sample.push_back(farthest);
    nearest = nearest.cwiseMin((points.rowwise() - points.row(farthest)).rowwise().squaredNorm());
  }
  return sample;
}

// nanoflann view of the cloud's positions.
struct CloudAdaptor {
  const Points* points = nullptr;
  size_t kdtree_get_point_count() const { return static_cast<size_t>(points->rows()); }
  double kdtree_get_pt(size_t i, size_t dim) const { return (*points)(i, dim); }
  template <class BoundingBox>
  bool kdtree_get_bbox(BoundingBox&) const {
    return false;
  }
};

struct ScanCloud::Tree {
  using Index = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, CloudAdaptor>,
                                                    CloudAdaptor, 3, std::uint32_t>;
  CloudAdaptor adaptor;
  std::unique_ptr<Index> index;
};

ScanCloud::ScanCloud(const Points& positions, const Points& normals, double voxel_size)
    : voxel_size_(voxel_size), tree_(std::make_unique<Tree>()) {
  CHECK_GT(voxel_size, 0.0);
  CHECK_EQ(positions.rows(), normals.rows());
  CHECK_GT(positions.rows(), 0);
  // One point per occupied voxel: the first vertex that falls in it (vertex order is arbitrary
  // but fixed, so the cloud is deterministic).
  const Eigen::RowVector3d origin = positions.colwise().minCoeff();
  std::unordered_map<std::uint64_t, int> first_in_voxel;
  first_in_voxel.reserve(positions.rows());
  std::vector<int> kept;
  for (int i = 0; i < positions.rows(); ++i) {
    if (normals.row(i).squaredNorm() == 0.0) continue;  // Unreferenced or degenerate vertex.
    const Eigen::Array3d cell = ((positions.row(i) - origin) / voxel_size).array().floor();
    const std::uint64_t key = (static_cast<std::uint64_t>(cell(0)) << 42) ^
                              (static_cast<std::uint64_t>(cell(1)) << 21) ^
                              static_cast<std::uint64_t>(cell(2));
    if (first_in_voxel.emplace(key, i).second) kept.push_back(i);
  }
  if (kept.empty()) {
    ThrowExpected("scan", "triangles with a non-zero area", "only degenerate triangles");
  }
  positions_.resize(static_cast<int>(kept.size()), 3);
  normals_.resize(static_cast<int>(kept.size()), 3);
  for (size_t k = 0; k < kept.size(); ++k) {
    positions_.row(k) = positions.row(kept[k]);
    normals_.row(k) = normals.row(kept[k]);
  }
  tree_->adaptor.points = &positions_;
  tree_->index = std::make_unique<Tree::Index>(3, tree_->adaptor,
                                               nanoflann::KDTreeSingleIndexAdaptorParams(10));
  tree_->index->buildIndex();
}

ScanCloud::~ScanCloud() = default;

namespace {

// nanoflann result set keeping the nearest point closer than an initial bound.
class BoundedNearest {
 public:
  explicit BoundedNearest(double max_squared_distance) : best_squared_(max_squared_distance) {}
  bool full() const { return true; }
  bool addPoint(double squared_distance, std::uint32_t index) {
    if (squared_distance < best_squared_) {
      best_squared_ = squared_distance;
      best_ = static_cast<int>(index);
    }
    return true;
  }
  double worstDist() const { return best_squared_; }
  int best() const { return best_; }

 private:
  double best_squared_;
  int best_ = -1;
};

}  // namespace

int ScanCloud::NearestWithin(const Eigen::Vector3d& query, double radius,
                             double* squared_distance) const {
  BoundedNearest result(radius * radius);
  tree_->index->findNeighbors(result, query.data(), nanoflann::SearchParams(0, 0.0f, false));
  *squared_distance = result.worstDist();
  return result.best();
}

double InlierFraction(const AlignTemplate& tmpl, const std::vector<int>& sample,
                      const ScanCloud& cloud, const Sim3& scan_from_template, double tau) {
  if (sample.empty()) return 0.0;
  const double limit = tau * scan_from_template.scale * tmpl.radius + 0.5 * cloud.voxel_size();
  int inliers = 0;
  for (const int i : sample) {
    const Eigen::Vector3d y = scan_from_template * Eigen::Vector3d(tmpl.positions.row(i));
    double d2 = 0.0;
    const int nearest = cloud.NearestWithin(y, limit, &d2);
    if (nearest < 0) continue;
    const Eigen::Vector3d n = scan_from_template.rotation * tmpl.normals.row(i).transpose();
    if (cloud.normals().row(nearest).dot(n) >= kMinNormalCosine) ++inliers;
  }
  return static_cast<double>(inliers) / static_cast<double>(sample.size());
}

namespace {

// Starting rotations: the identity, then rings of rotations by multiples of kRotationStepDeg
// about the six axis directions +-x, +-y, +-z, up to max_deg (one ring of 6 for 30 degrees).
// The refinement of stage 2 closes the remaining gap (up to ~15 degrees) to any rotation in
// between.
constexpr double kRotationStepDeg = 20.0;

std::vector<Eigen::Matrix3d> RotationHypotheses(double max_deg) {
  std::vector<Eigen::Matrix3d> rotations = {Eigen::Matrix3d::Identity()};
  for (double angle = kRotationStepDeg; angle < max_deg + 0.5 * kRotationStepDeg;
       angle += kRotationStepDeg) {
    for (int k = 0; k < 3; ++k) {
      for (const double sign : {1.0, -1.0}) {
        rotations.push_back(
            Eigen::AngleAxisd(angle * M_PI / 180.0, sign * Eigen::Vector3d::Unit(k)).toRotationMatrix());
      }
    }
  }
  return rotations;
}

}  // namespace

std::vector<Eigen::Matrix3d> FacingBases(const Eigen::Vector3d& template_facing,
                                         const Eigen::Vector3d& scan_facing,
                                         double max_rotation_deg) {
  // A face template with its neck and ears faces its front by ~0.5-0.7, a range scan its scanner
  // by ~0.5-0.9; a closed or two-sided surface (a whole-head mesh) by less than 0.1.
  constexpr double kMinFacing = 0.3;
  constexpr int kRolls = 6;
  if (template_facing.norm() < kMinFacing || scan_facing.norm() < kMinFacing) return {};
  const Eigen::Vector3d from = template_facing.normalized();
  const Eigen::Vector3d to = scan_facing.normalized();
  if (std::acos(std::clamp(from.dot(to), -1.0, 1.0)) * 180.0 / M_PI <= max_rotation_deg) return {};
  const Eigen::Matrix3d onto = Eigen::Quaterniond::FromTwoVectors(from, to).toRotationMatrix();
  std::vector<Eigen::Matrix3d> bases;
  for (int k = 0; k < kRolls; ++k) {
    bases.push_back(Eigen::AngleAxisd(2.0 * M_PI * k / kRolls, to).toRotationMatrix() * onto);
  }
  return bases;
}

namespace {

struct Hypothesis {
  Sim3 pose;
  double score = 0.0;
};

// Unit directions binned to the nearest of kNumBins near-uniform (Fibonacci) directions, with
// for every bin the set of bins whose directions may hold a normal within 60 degrees of one in
// it (60 degrees plus twice the bins' angular radius, ~25 degrees).
class NormalBins {
 public:
  static constexpr int kNumBins = 32;
  NormalBins() {
    for (int k = 0; k < kNumBins; ++k) {
      const double z = 1.0 - (2.0 * k + 1.0) / kNumBins;
      const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
      const double phi = k * M_PI * (3.0 - std::sqrt(5.0));
      directions_[k] = Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z);
    }
    const double min_cosine = std::cos((60.0 + 2.0 * 25.0) * M_PI / 180.0);
    for (int a = 0; a < kNumBins; ++a) {
      compatible_[a] = 0;
      for (int b = 0; b < kNumBins; ++b) {
        if (directions_[a].dot(directions_[b]) >= min_cosine) compatible_[a] |= 1u << b;
      }
    }
  }
  int Bin(const Eigen::Vector3d& direction) const {
    int best = 0;
    double best_dot = -2.0;
    for (int k = 0; k < kNumBins; ++k) {
      const double dot = directions_[k].dot(direction);
      if (dot > best_dot) {
        best_dot = dot;
        best = k;
      }
    }
    return best;
  }
  std::uint32_t Compatible(int bin) const { return compatible_[bin]; }

 private:
  Eigen::Vector3d directions_[kNumBins];
  std::uint32_t compatible_[kNumBins];
};

// Which normal bins the cloud holds near every cell of a grid of edge `cell`: each cloud point
// marks its cell and the 26 around it, so a query finds the points within one cell (and some
// within two) with a single lookup. For scoring thousands of coarse hypotheses fast.
class OccupancyGrid {
 public:
  OccupancyGrid(const ScanCloud& cloud, const std::vector<int>& cloud_bins, double cell)
      : cell_(cell) {
    origin_ = cloud.positions().colwise().minCoeff().transpose();
    // The cells the points fall in first (many points share one), then their 3x3x3 blocks.
    std::unordered_map<std::uint64_t, std::uint32_t> own;
    own.reserve(static_cast<size_t>(cloud.size()));
    for (int i = 0; i < cloud.size(); ++i) {
      own[Key(Cell(cloud.positions().row(i).transpose()))] |= 1u << cloud_bins[i];
    }
    masks_.reserve(own.size() * 8);
    for (const auto& [key, mask] : own) {
      const Eigen::Vector3i c = Unkey(key);
      for (int dx = -1; dx <= 1; ++dx) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dz = -1; dz <= 1; ++dz) masks_[Key(c + Eigen::Vector3i(dx, dy, dz))] |= mask;
        }
      }
    }
  }
  // Bins present near `point` (0 when none).
  std::uint32_t Mask(const Eigen::Vector3d& point) const {
    const auto it = masks_.find(Key(Cell(point)));
    return it == masks_.end() ? 0u : it->second;
  }

 private:
  Eigen::Vector3i Cell(const Eigen::Vector3d& point) const {
    // Clamped so that a far-away query (a bad hypothesis) cannot overflow the key.
    const Eigen::Array3d c = ((point - origin_) / cell_).array().floor().max(-1e5).min(1e5);
    return c.cast<int>().matrix();
  }
  static constexpr std::int64_t kOffset = 1 << 20;
  static std::uint64_t Key(const Eigen::Vector3i& c) {
    return (static_cast<std::uint64_t>(c.x() + kOffset) << 42) |
           (static_cast<std::uint64_t>(c.y() + kOffset) << 21) |
           static_cast<std::uint64_t>(c.z() + kOffset);
  }
  static Eigen::Vector3i Unkey(std::uint64_t key) {
    constexpr std::uint64_t kMask = (1u << 21) - 1;
    return Eigen::Vector3i(static_cast<int>(static_cast<std::int64_t>((key >> 42) & kMask) - kOffset),
                           static_cast<int>(static_cast<std::int64_t>((key >> 21) & kMask) - kOffset),
                           static_cast<int>(static_cast<std::int64_t>(key & kMask) - kOffset));
  }
  double cell_;
  Eigen::Vector3d origin_;
  std::unordered_map<std::uint64_t, std::uint32_t> masks_;
};

// Fraction of `sample` whose moved positions fall near cloud points of a compatible normal bin;
// -1 as soon as the hypothesis cannot reach `floor`. `normal_bins` are the bins of the sample's
// normals rotated by the hypothesis' rotation.
double GridInlierFraction(const OccupancyGrid& grid, const NormalBins& bins, const Points& moved,
                          const std::vector<int>& normal_bins, double floor) {
  const int n = static_cast<int>(moved.rows());
  const int needed = static_cast<int>(std::ceil(floor * n));
  int inliers = 0;
  for (int k = 0; k < n; ++k) {
    if (inliers + (n - k) < needed) return -1.0;
    if (grid.Mask(moved.row(k).transpose()) & bins.Compatible(normal_bins[k])) ++inliers;
  }
  return static_cast<double>(inliers) / n;
}

// Iterations [begin, end) of a short robust SICP on the cloud with `total` iterations: nearest
// cloud points, the normal test, a distance threshold annealed geometrically from `coarse` to
// `fine` (fractions of the template size) over the `total` iterations, point-to-plane steps,
// the scale kept within `bounds`.
void RefineOnCloud(const AlignTemplate& tmpl, const Points& source, const Points& source_normals,
                   const ScanCloud& cloud, const ScaleBounds& bounds, bool estimate_scale,
                   int begin, int end, int total, double coarse, double fine, Sim3* pose) {
  PointToPlaneSolveOptions solve;
  solve.max_steps = 2;
  solve.estimate_scale = estimate_scale;
  solve.bounds = bounds;
  const int n = static_cast<int>(source.rows());
  Points target(n, 3), normals(n, 3);
  Eigen::VectorXd weights(n);
  for (int iteration = begin; iteration < end; ++iteration) {
    const double fraction = total > 1 ? static_cast<double>(iteration) / (total - 1) : 1.0;
    const double threshold = coarse * std::pow(fine / coarse, fraction) * pose->scale * tmpl.radius;
    int accepted = 0;
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector3d y = *pose * Eigen::Vector3d(source.row(k));
      double d2 = 0.0;
      const int nearest = cloud.NearestWithin(y, threshold, &d2);
      const bool compatible =
          nearest >= 0 &&
          cloud.normals().row(nearest).dot(pose->rotation * source_normals.row(k).transpose()) >=
              kMinNormalCosine;
      if (compatible) {
        target.row(k) = cloud.positions().row(nearest);
        normals.row(k) = cloud.normals().row(nearest);
      } else {
        target.row(k) = y.transpose();
        normals.row(k) = Eigen::RowVector3d::UnitZ();
      }
      weights(k) = compatible ? 1.0 : 0.0;
      accepted += compatible;
    }
    if (accepted < 10) return;
    if (!EstimateSimilarityPointToPlane(source, target, normals, weights, solve, pose)) return;
  }
}

// Hypotheses are distinct when they differ by more than a fifth of the template size in the
// position of the template's centroid, 10 % in scale or 10 degrees in rotation.
bool SameHypothesis(const AlignTemplate& tmpl, const Sim3& a, const Sim3& b) {
  const double h = a.scale * tmpl.radius;
  return (a * tmpl.centroid - b * tmpl.centroid).norm() < 0.2 * h &&
         std::abs(std::log(a.scale / b.scale)) < std::log(1.1) &&
         RotationAngleDeg(a.rotation, b.rotation) < 10.0;
}

}  // namespace

GlobalSearchResult GlobalSearch(const AlignTemplate& tmpl, const ScanCloud& cloud,
                                const Sim3& centroid_start, const Eigen::Vector3d& scan_facing,
                                const SicpOptions& options) {
  const Stopwatch stopwatch;
  GlobalSearchResult result;

  // Stage 1: score many raw hypotheses coarsely on occupancy grids. Starting scales around
  // eq. 3's s0, mostly below it (extra geometry in the scan inflates s0); the template's middle
  // vertex placed on scan points spread over the whole scan; the axis-aligned starting
  // rotations. A grid per scale, with cells of a tenth of the template size there.
  constexpr int kAnchors = 96;
  constexpr int kCoarseSample = 64;
  constexpr double kCoarseCell = 0.1;
  constexpr int kKept = 16;
  const std::vector<double> scale_factors =
      options.estimate_scale ? std::vector<double>{1.3, 1.0, 0.77, 0.6, 0.46, 0.35}
                             : std::vector<double>{1.0};
  std::vector<Eigen::Matrix3d> rotations = RotationHypotheses(options.init_max_rotation_deg);
  for (const Eigen::Matrix3d& base :
       FacingBases(tmpl.facing, scan_facing, options.init_max_rotation_deg)) {
    for (const Eigen::Matrix3d& turn : RotationHypotheses(kRotationStepDeg)) {
      rotations.push_back(base * turn);
    }
  }
  // Anchors spread by farthest-point sampling over at most 2000 evenly strided cloud points
  // (sampling the whole cloud would cost kAnchors passes over it for no visible gain).
  const int stride = std::max(1, cloud.size() / 2000);
  std::vector<int> strided;
  for (int i = 0; i < cloud.size(); i += stride) strided.push_back(i);
  Points strided_points(static_cast<int>(strided.size()), 3);
  for (size_t k = 0; k < strided.size(); ++k) strided_points.row(k) = cloud.positions().row(strided[k]);
  std::vector<int> anchors;
  for (const int k : FarthestPointSample(strided_points, kAnchors, options.seed + 11)) {
    anchors.push_back(strided[k]);
  }
  int middle = 0;
  (tmpl.positions.rowwise() - tmpl.centroid.transpose()).rowwise().squaredNorm().minCoeff(&middle);
  const Eigen::Vector3d p_middle = tmpl.positions.row(middle).transpose();
  const std::vector<int> coarse_sample =
      FarthestPointSample(tmpl.positions, kCoarseSample, options.seed + 12);
  const NormalBins bins;
  std::vector<int> cloud_bins(cloud.size());
  for (int i = 0; i < cloud.size(); ++i) cloud_bins[i] = bins.Bin(cloud.normals().row(i));
  Points coarse_points(kCoarseSample, 3), coarse_normals(kCoarseSample, 3);
  for (int k = 0; k < static_cast<int>(coarse_sample.size()); ++k) {
    coarse_points.row(k) = tmpl.positions.row(coarse_sample[k]);
    coarse_normals.row(k) = tmpl.normals.row(coarse_sample[k]);
  }
  coarse_points.conservativeResize(static_cast<int>(coarse_sample.size()), 3);
  coarse_normals.conservativeResize(static_cast<int>(coarse_sample.size()), 3);
  std::vector<std::vector<int>> rotated_bins(rotations.size());
  for (size_t r = 0; r < rotations.size(); ++r) {
    for (int k = 0; k < coarse_normals.rows(); ++k) {
      rotated_bins[r].push_back(bins.Bin(rotations[r] * coarse_normals.row(k).transpose()));
    }
  }

  std::vector<Hypothesis> kept;  // Best first, at most `capacity` (before suppression).
  const size_t capacity = 4 * kKept;
  for (const double factor : scale_factors) {
    const double scale = centroid_start.scale * factor;
    const OccupancyGrid grid(cloud, cloud_bins, kCoarseCell * scale * tmpl.radius);
    for (size_t r = 0; r < rotations.size(); ++r) {
      const Points rotated = (coarse_points * rotations[r].transpose()) * scale;
      const Eigen::Vector3d middle_moved = scale * (rotations[r] * p_middle);
      for (const int anchor : anchors) {
        const Eigen::Vector3d translation =
            cloud.positions().row(anchor).transpose() - middle_moved;
        const Points moved = rotated.rowwise() + translation.transpose();
        const double floor = kept.size() < capacity ? 0.0 : kept.back().score + 1e-12;
        ++result.hypotheses;
        const double score = GridInlierFraction(grid, bins, moved, rotated_bins[r], floor);
        if (score < 0.0) continue;
        Hypothesis hypothesis;
        hypothesis.pose.scale = scale;
        hypothesis.pose.rotation = rotations[r];
        hypothesis.pose.translation = translation;
        hypothesis.score = score;
        const auto at = std::upper_bound(
            kept.begin(), kept.end(), hypothesis,
            [](const Hypothesis& a, const Hypothesis& b) { return a.score > b.score; });
        kept.insert(at, hypothesis);
        if (kept.size() > capacity) kept.pop_back();
      }
    }
  }
  const double stage1_seconds = stopwatch.Seconds();
  const Stopwatch stage2_stopwatch;

  // Stage 2: the best distinct hypotheses refined by a short robust SICP on the cloud, in rounds
  // of successive halving: all for a few iterations, the best third for more, the best three to
  // the end, each round scored finer. The winner goes on to the SICP iterations on the surface.
  constexpr int kRefineSample = 256;
  constexpr int kRound1Iterations = 5;
  constexpr size_t kRound1Survivors = 6;
  constexpr int kRound1Sample = 128;
  constexpr int kTotalIterations = 20;
  struct Round {
    int end_iteration;
    double tau;
    size_t survivors;  // Kept after this round.
    int sample;        // Leading vertices of the farthest-point sample (itself well spread).
  };
  const Round rounds[] = {{kRound1Iterations, 0.1, kRound1Survivors, kRound1Sample},
                          {14, 0.05, 3, kRefineSample},
                          {kTotalIterations, 0.05, 1, kRefineSample}};
  const std::vector<int> refine_sample =
      FarthestPointSample(tmpl.positions, kRefineSample, options.seed + 13);
  Points refine_points(static_cast<int>(refine_sample.size()), 3),
      refine_normals(static_cast<int>(refine_sample.size()), 3);
  for (size_t k = 0; k < refine_sample.size(); ++k) {
    refine_points.row(k) = tmpl.positions.row(refine_sample[k]);
    refine_normals.row(k) = tmpl.normals.row(refine_sample[k]);
  }
  struct Candidate {
    Hypothesis hypothesis;
    ScaleBounds bounds;  // A factor 1.5 either way of the hypothesis' scale.
  };
  std::vector<Candidate> candidates;
  for (size_t k = 0; k < kept.size() && candidates.size() < kKept; ++k) {
    bool duplicate = false;
    for (const Candidate& other : candidates) {
      duplicate = duplicate || SameHypothesis(tmpl, other.hypothesis.pose, kept[k].pose);
    }
    if (duplicate) continue;
    Candidate candidate;
    candidate.hypothesis = kept[k];
    candidate.bounds.min_scale = kept[k].pose.scale / 1.5;
    candidate.bounds.max_scale = kept[k].pose.scale * 1.5;
    candidates.push_back(candidate);
  }
  int begin_iteration = 0;
  for (const Round& round : rounds) {
    // A template smaller than the sample uses all its vertices.
    const int count = std::min(round.sample, static_cast<int>(refine_sample.size()));
    const Points points = refine_points.topRows(count);
    const Points normals = refine_normals.topRows(count);
    const std::vector<int> scored(refine_sample.begin(), refine_sample.begin() + count);
    // Candidates refine independently: one per core at a time.
    ParallelChunks(static_cast<int>(candidates.size()), 1, [&](int first, int last) {
      for (int c = first; c < last; ++c) {
        Candidate& candidate = candidates[c];
        RefineOnCloud(tmpl, points, normals, cloud, candidate.bounds, options.estimate_scale,
                      begin_iteration, round.end_iteration, kTotalIterations, 0.5, 0.04,
                      &candidate.hypothesis.pose);
        candidate.hypothesis.score =
            InlierFraction(tmpl, scored, cloud, candidate.hypothesis.pose, round.tau);
      }
    });
    std::stable_sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
      return a.hypothesis.score > b.hypothesis.score;
    });
    VLOG(2) << "global search round to iteration " << round.end_iteration << ": "
            << candidates.size() << " candidates, best score "
            << (candidates.empty() ? 0.0 : candidates[0].hypothesis.score);
    if (candidates.size() > round.survivors) candidates.resize(round.survivors);
    begin_iteration = round.end_iteration;
  }
  VLOG(1) << "global search: stage 1 " << result.hypotheses << " hypotheses in " << stage1_seconds
          << " s, stage 2 in " << stage2_stopwatch.Seconds() << " s";
  result.scan_from_template = centroid_start;
  if (!candidates.empty()) {
    result.scan_from_template = candidates[0].hypothesis.pose;
    result.score = candidates[0].hypothesis.score;
  }
  return result;
}

}  // namespace facefit
