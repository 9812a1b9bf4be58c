// facefit bench-closest: speed of nearest-vertex and exact closest-surface-point queries on a
// synthetic range scan, against a brute-force baseline measured in the same run.

#include <gflags/gflags.h>
#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags_common.h"
#include "facefit/geometry/closest_point.h"
#include "facefit/geometry/point_triangle.h"
#include "facefit/mesh/normals.h"
#include "facefit/mesh/topology.h"
#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"

DEFINE_string(bench_closest_queries, "10000,100000",
              "Comma-separated query counts to time (each a positive integer).");
DEFINE_int32(bench_closest_grid, 370,
             "Scan grid side in samples (>= 16); 370 gives about 100k vertices after the holes.");
DEFINE_int32(bench_closest_brute_force_queries, 200,
             "Queries timed by brute force over every triangle and vertex (>= 1); also checked "
             "against the index.");
DEFINE_int32(bench_closest_repeats, 3,
             "Timing repeats per row (>= 1); the fastest is reported.");

namespace facefit::app {
namespace {

struct BenchClosestOptions {
  // Query counts to time. Default {10000, 100000}.
  std::vector<int> query_counts = {10000, 100000};
  // Scan grid side in samples, >= 16. Default 370 (about 100k vertices).
  int grid = 370;
  // Queries for the brute-force baseline, >= 1. Default 200.
  int brute_force_queries = 200;
  // Repeats per timing; the fastest is kept, >= 1. Default 3.
  int repeats = 3;
  // Seed of the scan noise, holes and queries. Default 1.
  unsigned seed = 1;

  void Check() const {
    if (query_counts.empty()) ThrowExpected("--bench_closest_queries", "at least one count", "none");
    for (int count : query_counts) {
      if (count < 1) {
        ThrowExpected("--bench_closest_queries", "positive counts", std::to_string(count));
      }
    }
    if (grid < 16) ThrowExpected("--bench_closest_grid", ">= 16", std::to_string(grid));
    if (brute_force_queries < 1) {
      ThrowExpected("--bench_closest_brute_force_queries", ">= 1",
                    std::to_string(brute_force_queries));
    }
    if (repeats < 1) ThrowExpected("--bench_closest_repeats", ">= 1", std::to_string(repeats));
  }
};

std::vector<int> ParseCounts(const std::string& text) {
  std::vector<int> counts;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    try {
      size_t used = 0;
      const long value = std::stol(item, &used);
      if (used != item.size() || value > std::numeric_limits<int>::max()) throw std::out_of_range("");
      counts.push_back(static_cast<int>(value));
    } catch (const std::exception&) {
      ThrowExpected("--bench_closest_queries", "comma-separated integers", "'" + item + "'");
    }
  }
  return counts;
}

// A face-sized range scan in millimetres: a grid seen from +z over a 200 x 240 mm ellipsoid cap
// (steep flanks give the skinny triangles of grazing views), 0.1 mm noise, missing samples in
// eye and nostril holes and random dropouts, and the flanks past 80 degrees dropped.
Mesh MakeRangeScan(int grid, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double rx = 100.0, ry = 120.0, rz = 90.0;
  std::vector<int> id((grid + 1) * (grid + 1), -1);
  std::vector<Eigen::Vector3d> positions;
  // Dropout holes: random discs of 1-4 mm.
  std::vector<Eigen::Vector3d> dropouts;  // x, y, radius.
  for (int h = 0; h < 40; ++h) {
    dropouts.emplace_back(rx * (1.6 * uniform(rng) - 0.8), ry * (1.6 * uniform(rng) - 0.8),
                          1.0 + 3.0 * uniform(rng));
  }
  const Eigen::Vector3d features[] = {{-32, 25, 12}, {32, 25, 12}, {-8, -20, 4}, {8, -20, 4}};
  for (int j = 0; j <= grid; ++j) {
    for (int i = 0; i <= grid; ++i) {
      const double x = rx * (2.0 * i / grid - 1.0), y = ry * (2.0 * j / grid - 1.0);
      const double r2 = (x * x) / (rx * rx) + (y * y) / (ry * ry);
      if (r2 > 0.97) continue;  // Flank beyond about 80 degrees: the scanner sees nothing.
      bool hole = false;
      for (const Eigen::Vector3d& disc : features) {
        hole |= std::hypot(x - disc(0), y - disc(1)) < disc(2);
      }
      for (const Eigen::Vector3d& disc : dropouts) {
        hole |= std::hypot(x - disc(0), y - disc(1)) < disc(2);
      }
      if (hole) continue;
      const double z = rz * std::sqrt(1.0 - r2) + 3.0 * std::sin(x / 9.0) * std::cos(y / 11.0) +
                       noise(rng);
      id[j * (grid + 1) + i] = static_cast<int>(positions.size());
      positions.emplace_back(x, y, z);
    }
  }
  std::vector<Eigen::Vector3i> triangles;
  for (int j = 0; j < grid; ++j) {
    for (int i = 0; i < grid; ++i) {
      const int a = id[j * (grid + 1) + i], b = id[j * (grid + 1) + i + 1];
      const int c = id[(j + 1) * (grid + 1) + i], d = id[(j + 1) * (grid + 1) + i + 1];
      if (a >= 0 && b >= 0 && d >= 0) triangles.emplace_back(a, b, d);
      if (a >= 0 && d >= 0 && c >= 0) triangles.emplace_back(a, d, c);
    }
  }
  Mesh mesh;
  mesh.positions.resize(static_cast<int>(positions.size()), 3);
  for (size_t v = 0; v < positions.size(); ++v) mesh.positions.row(v) = positions[v];
  mesh.triangles.resize(static_cast<int>(triangles.size()), 3);
  for (size_t f = 0; f < triangles.size(); ++f) mesh.triangles.row(f) = triangles[f];
  return RemoveDegenerateAndUnreferenced(mesh).mesh;
}

// How far (mm) the queries of a roughly aligned template lie from the scan, along its normals and
// sideways.
constexpr double kAlignedAlong = 3.0, kAlignedSideways = 1.0;

// Random scan points moved along the normal by N(0, along) and sideways by N(0, sideways):
// along 3 mm and sideways 1 mm is how a roughly aligned template sits around a scan, a fifth of an
// edge along and none sideways how a fitted one does.
Points MakeQueries(const Mesh& scan, int count, double along, double sideways, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_int_distribution<int> vertex(0, scan.num_vertices() - 1);
  const Points normals = VertexNormals(scan.positions, scan.triangles);
  Points queries(count, 3);
  for (int i = 0; i < count; ++i) {
    const int v = vertex(rng);
    queries.row(i) = scan.positions.row(v) + along * normal(rng) * normals.row(v);
    queries.row(i) += sideways * Eigen::RowVector3d(normal(rng), normal(rng), normal(rng));
  }
  return queries;
}

// `queries` each moved by `step` in a random direction.
Points MovedQueries(const Points& queries, double step, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Points moved = queries;
  for (int i = 0; i < moved.rows(); ++i) {
    const Eigen::RowVector3d direction(normal(rng), normal(rng), normal(rng));
    moved.row(i) += step * direction.normalized();
  }
  return moved;
}

template <typename Work>
double BestSeconds(int repeats, const Work& work) {
  double best = std::numeric_limits<double>::infinity();
  for (int r = 0; r < repeats; ++r) {
    const Stopwatch stopwatch;
    work();
    best = std::min(best, stopwatch.Seconds());
  }
  return best;
}

int RunBenchClosest(const std::vector<std::string>& positional) {
  if (!positional.empty()) ThrowExpected("bench-closest", "no positional arguments", positional[0]);
  BenchClosestOptions options;
  options.query_counts = ParseCounts(FLAGS_bench_closest_queries);
  options.grid = FLAGS_bench_closest_grid;
  options.brute_force_queries = FLAGS_bench_closest_brute_force_queries;
  options.repeats = FLAGS_bench_closest_repeats;
  options.seed = static_cast<unsigned>(FLAGS_seed);
  options.Check();

  const Mesh scan = MakeRangeScan(options.grid, options.seed);
  const Stopwatch build_stopwatch;
  const SurfaceIndex index(scan);
  const double build_seconds = build_stopwatch.Seconds();
  const int boundary = static_cast<int>(BoundaryLoops(scan.triangles, scan.num_vertices()).size());
  const double mean_edge = MeanEdgeLength(scan.positions, scan.triangles);
  std::printf(
      "scan: %d vertices, %d triangles, %d boundary loops, mean edge %.3f mm; "
      "index built in %.1f ms\n",
      scan.num_vertices(), scan.num_triangles(), boundary, mean_edge, 1e3 * build_seconds);

  // Brute-force baselines on a small query set, which also checks the index's answers.
  const Points brute_queries = MakeQueries(scan, options.brute_force_queries, kAlignedAlong,
                                           kAlignedSideways, options.seed + 1);
  std::vector<double> brute_distance(brute_queries.rows());
  const double brute_surface_seconds = BestSeconds(1, [&] {
    for (int i = 0; i < brute_queries.rows(); ++i) {
      double best = std::numeric_limits<double>::infinity();
      const Eigen::Vector3d q = brute_queries.row(i);
      for (int f = 0; f < scan.num_triangles(); ++f) {
        Eigen::Vector3d point, bary;
        best = std::min(best, ClosestPointOnTriangle(q, scan.positions.row(scan.triangles(f, 0)),
                                                     scan.positions.row(scan.triangles(f, 1)),
                                                     scan.positions.row(scan.triangles(f, 2)),
                                                     &point, &bary));
      }
      brute_distance[i] = std::sqrt(best);
    }
  });
  std::vector<double> brute_vertex(brute_queries.rows());
  const double brute_vertex_seconds = BestSeconds(1, [&] {
    for (int i = 0; i < brute_queries.rows(); ++i) {
      brute_vertex[i] = (scan.positions.rowwise() - brute_queries.row(i)).rowwise().squaredNorm().minCoeff();
    }
  });
  // Both are exact; only the rounding of the two distance sums may differ.
  constexpr double kAgreement = 1e-12;
  int surface_mismatches = 0, vertex_mismatches = 0;
  for (int i = 0; i < brute_queries.rows(); ++i) {
    const SurfacePoint p = index.Closest(brute_queries.row(i).transpose());
    double squared = 0.0;
    index.NearestVertex(brute_queries.row(i).transpose(), &squared);
    surface_mismatches += std::abs(p.distance - brute_distance[i]) > kAgreement * brute_distance[i];
    vertex_mismatches += std::abs(squared - brute_vertex[i]) > kAgreement * brute_vertex[i];
  }
  const double brute_surface_rate = brute_queries.rows() / brute_surface_seconds;
  const double brute_vertex_rate = brute_queries.rows() / brute_vertex_seconds;
  std::printf("brute force (%d queries): surface %.0f queries/s, vertex %.0f queries/s; "
              "index disagrees on %d surface and %d vertex answers\n\n",
              options.brute_force_queries, brute_surface_rate, brute_vertex_rate,
              surface_mismatches, vertex_mismatches);

  std::printf("%-10s %-16s %-8s %14s %12s %14s\n", "queries", "search", "threads", "queries/s",
              "us/query", "x brute force");
  for (int count : options.query_counts) {
    const Points queries =
        MakeQueries(scan, count, kAlignedAlong, kAlignedSideways, options.seed + 2);
    auto row = [&](const char* search, const char* threads, double seconds, double baseline) {
      const double rate = count / seconds;
      std::printf("%-10d %-16s %-8s %14.0f %12.3f %14.0f\n", count, search, threads, rate,
                  1e6 * seconds / count, rate / baseline);
    };
    double checksum = 0.0;  // Keeps the timed loops from being optimised away.
    row("vertex", "1", BestSeconds(options.repeats, [&] {
          for (int i = 0; i < count; ++i) checksum += index.NearestVertex(queries.row(i).transpose());
        }), brute_vertex_rate);
    row("vertex", "all", BestSeconds(options.repeats, [&] {
          checksum += index.NearestVertexAll(queries).back();
        }), brute_vertex_rate);
    row("exact surface", "1", BestSeconds(options.repeats, [&] {
          for (int i = 0; i < count; ++i) checksum += index.Closest(queries.row(i).transpose()).distance;
        }), brute_surface_rate);
    row("exact surface", "all", BestSeconds(options.repeats, [&] {
          checksum += index.ClosestAll(queries).back().distance;
        }), brute_surface_rate);
    // A fit's queries: template vertices within the fit's RMS (a fifth of an edge here) of the
    // scan, which move by about a tenth of an edge in a late iteration. Timed afresh, and with
    // what the call before the move kept (NearbyTriangles); every repeat starts from that state.
    const Points near = MakeQueries(scan, count, 0.2 * mean_edge, 0.0, options.seed + 3);
    row("near surface", "all",
        BestSeconds(options.repeats, [&] { checksum += index.ClosestAll(near).back().distance; }),
        brute_surface_rate);
    NearbyTriangles primed;
    index.ClosestAll(near, &primed);
    const Points moved = MovedQueries(near, 0.1 * mean_edge, options.seed + 4);
    double moved_seconds = std::numeric_limits<double>::infinity();
    std::vector<SurfacePoint> moved_answers;
    long listed = 0;
    for (int r = 0; r < options.repeats; ++r) {
      NearbyTriangles nearby = primed;
      const Stopwatch stopwatch;
      moved_answers = index.ClosestAll(moved, &nearby);
      moved_seconds = std::min(moved_seconds, stopwatch.Seconds());
      listed = nearby.num_listed_answers();
    }
    row("near, moved", "all", moved_seconds, brute_surface_rate);
    std::printf("%-10s (near, moved: %.1f %% of the answers from the lists)\n", "",
                100.0 * listed / count);
    const std::vector<SurfacePoint> fresh = index.ClosestAll(moved);
    for (int i = 0; i < count; ++i) {
      surface_mismatches += moved_answers[i].distance != fresh[i].distance;
    }
    VLOG(1) << "checksum " << checksum;
  }
  if (surface_mismatches > 0) {
    std::printf("index disagrees with itself or the brute force on %d surface answers\n",
                surface_mismatches);
  }
  return surface_mismatches + vertex_mismatches == 0 ? 0 : 1;
}

}  // namespace

FACEFIT_REGISTER_COMMAND("bench-closest",
                         "Benchmark nearest-vertex and exact closest-point queries on a scan",
                         "[--bench_closest_queries=N,M] [--bench_closest_grid=N] [--seed=N]",
                         {"cmd_bench_closest.cc", "seed"}, RunBenchClosest);

}  // namespace facefit::app
