// facefit bench-io: load and save times of the mesh formats on one synthetic mesh.

#include <gflags/gflags.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <random>

#include "apps/command.h"
#include "apps/flags_common.h"
#include "facefit/io/read_mesh.h"
#include "facefit/util/errors.h"
#include "facefit/util/stopwatch.h"

DEFINE_int32(bench_io_vertices, 100000,
             "Approximate vertex count of the benchmark mesh (a square grid with noise); >= 100.");
DEFINE_int32(bench_io_runs, 5, "Timed repetitions per format (the median is reported); >= 1.");

namespace facefit::app {
namespace {

// A noisy height field over a square grid in millimetres, with per-vertex UVs.
Mesh MakeNoisyGrid(int side, std::uint64_t seed) {
  std::mt19937_64 random(seed);
  std::normal_distribution<double> noise(0.0, 0.1);
  Mesh mesh;
  mesh.positions.resize(side * side, 3);
  mesh.uvs.resize(side * side, 2);
  const double spacing = 200.0 / (side - 1);  // A 200 mm square, like a face scan.
  for (int r = 0; r < side; ++r) {
    for (int c = 0; c < side; ++c) {
      const int v = r * side + c;
      const double x = c * spacing, y = r * spacing;
      mesh.positions.row(v) << x, y, 30.0 * std::sin(x / 40.0) * std::cos(y / 50.0) + noise(random);
      mesh.uvs.row(v) << static_cast<double>(c) / (side - 1), static_cast<double>(r) / (side - 1);
    }
  }
  mesh.triangles.resize(2 * (side - 1) * (side - 1), 3);
  int f = 0;
  for (int r = 0; r + 1 < side; ++r) {
    for (int c = 0; c + 1 < side; ++c) {
      const int a = r * side + c, b = a + 1, d = a + side, e = d + 1;
      mesh.triangles.row(f++) << a, b, e;
      mesh.triangles.row(f++) << a, e, d;
    }
  }
  return mesh;
}

struct Timing {
  double wall_seconds;  // Median elapsed time.
  double cpu_seconds;   // Median process CPU time: steadier than wall time on a shared machine.
};

template <typename Function>
Timing MedianTiming(int runs, Function function) {
  std::vector<double> wall, cpu;
  for (int run = 0; run < runs; ++run) {
    const Stopwatch stopwatch;
    const std::clock_t cpu_start = std::clock();
    function();
    cpu.push_back(static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC);
    wall.push_back(stopwatch.Seconds());
  }
  std::nth_element(wall.begin(), wall.begin() + wall.size() / 2, wall.end());
  std::nth_element(cpu.begin(), cpu.begin() + cpu.size() / 2, cpu.end());
  return {wall[wall.size() / 2], cpu[cpu.size() / 2]};
}

int RunBenchIo(const std::vector<std::string>& positional) {
  if (!positional.empty()) ThrowExpected("facefit bench-io", "no positional arguments", positional[0]);
  if (FLAGS_bench_io_vertices < 100) {
    ThrowExpected("--bench_io_vertices", "a value >= 100", std::to_string(FLAGS_bench_io_vertices));
  }
  if (FLAGS_bench_io_runs < 1) {
    ThrowExpected("--bench_io_runs", "a value >= 1", std::to_string(FLAGS_bench_io_runs));
  }
  const int side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(FLAGS_bench_io_vertices))));
  const Mesh mesh = MakeNoisyGrid(side, FLAGS_seed);
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("facefit-bench-io-" + std::to_string(getpid()));
  fs::create_directories(dir);

  struct Format {
    const char* name;
    const char* file;
    bool ascii;
  };
  const Format formats[] = {{"PLY binary", "mesh.ply", false},
                            {"PLY ASCII", "mesh_ascii.ply", true},
                            {"OBJ", "mesh.obj", false},
                            {"VRML", "mesh.wrl", false}};
  std::printf("bench-io: %d vertices, %d triangles, per-vertex UVs; median of %d runs\n",
              mesh.num_vertices(), mesh.num_triangles(), FLAGS_bench_io_runs);
  std::printf("%-11s %8s %8s %8s %10s %13s %11s\n", "format", "size MB", "write s", "read s",
              "read cpu s", "vertices/s", "read ratio");
  double baseline = 0.0;
  int exit_code = 0;
  for (const Format& format : formats) {
    const std::string path = (dir / format.file).string();
    const Timing write =
        MedianTiming(FLAGS_bench_io_runs, [&] { WriteMesh(path, mesh, format.ascii); });
    Mesh loaded;
    const Timing read = MedianTiming(FLAGS_bench_io_runs, [&] { loaded = ReadMesh(path); });
    if (loaded.num_vertices() != mesh.num_vertices() || loaded.num_triangles() != mesh.num_triangles()) {
      std::fprintf(stderr, "bench-io: %s round trip changed the counts\n", format.name);
      exit_code = 1;
    }
    if (baseline == 0.0) baseline = read.cpu_seconds;
    std::printf("%-11s %8.2f %8.4f %8.4f %10.4f %13.0f %10.2fx\n", format.name,
                fs::file_size(path) / 1e6, write.wall_seconds, read.wall_seconds, read.cpu_seconds,
                mesh.num_vertices() / read.cpu_seconds, read.cpu_seconds / baseline);
  }
  std::printf("vertices/s and read ratio use CPU time; the ratio is relative to PLY binary in this "
              "run (lower is faster).\n");
  std::error_code error;
  fs::remove_all(dir, error);
  return exit_code;
}

}  // namespace

FACEFIT_REGISTER_COMMAND("bench-io", "Benchmark mesh reading and writing per format",
                         "[--bench_io_vertices=N] [--bench_io_runs=N] [--seed=S]",
                         {"cmd_bench_io.cc", "seed"}, RunBenchIo);

}  // namespace facefit::app
