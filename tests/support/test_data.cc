#include "support/test_data.h"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace facefit::testing {
namespace fs = std::filesystem;

std::string SharedDataDir() {
  if (const char* env = std::getenv("FACEFIT_DATA_DIR"); env != nullptr && *env != '\0') {
    return fs::is_directory(env) ? std::string(env) : std::string();
  }
  const std::string compiled = FACEFIT_SHARED_DATA_DIR;
  return fs::is_directory(compiled) ? fs::canonical(compiled).string() : std::string();
}

std::string MakeTempDir(const std::string& prefix) {
  static std::atomic<int> counter{0};
  const fs::path dir = fs::temp_directory_path() /
                       (prefix + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

Mesh MakeGrid(int nx, int ny, double width, double height) {
  Mesh mesh;
  mesh.positions.resize((nx + 1) * (ny + 1), 3);
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) {
      mesh.positions.row(j * (nx + 1) + i) << width * i / nx, height * j / ny, 0.0;
    }
  }
  mesh.triangles.resize(2 * nx * ny, 3);
  int f = 0;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      mesh.triangles.row(f++) << a, b, d;
      mesh.triangles.row(f++) << a, d, c;
    }
  }
  return mesh;
}

Mesh MakeSphere(int stacks, int slices, double radius) {
  Mesh mesh;
  const int rings = stacks - 1;  // Rings of vertices between the two poles.
  mesh.positions.resize(rings * slices + 2, 3);
  mesh.positions.row(0) << 0, 0, radius;
  for (int r = 0; r < rings; ++r) {
    const double theta = M_PI * (r + 1) / stacks;
    for (int s = 0; s < slices; ++s) {
      const double phi = 2 * M_PI * s / slices;
      mesh.positions.row(1 + r * slices + s) << radius * std::sin(theta) * std::cos(phi),
          radius * std::sin(theta) * std::sin(phi), radius * std::cos(theta);
    }
  }
  const int south = rings * slices + 1;
  mesh.positions.row(south) << 0, 0, -radius;
  mesh.triangles.resize(2 * slices * (rings - 1) + 2 * slices, 3);
  int f = 0;
  for (int s = 0; s < slices; ++s) {
    const int s1 = (s + 1) % slices;
    mesh.triangles.row(f++) << 0, 1 + s, 1 + s1;
    for (int r = 0; r + 1 < rings; ++r) {
      const int a = 1 + r * slices + s, b = 1 + r * slices + s1;
      const int c = a + slices, d = b + slices;
      mesh.triangles.row(f++) << a, c, d;
      mesh.triangles.row(f++) << a, d, b;
    }
    mesh.triangles.row(f++) << south, 1 + (rings - 1) * slices + s1, 1 + (rings - 1) * slices + s;
  }
  return mesh;
}

int RunCommand(const std::string& command, std::string* output) {
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  std::array<char, 4096> buffer;
  std::string text;
  size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) text.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  if (output != nullptr) *output = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string FacefitBinary() { return FACEFIT_BINARY; }

Outcome RunFacefit(const std::string& arguments) {
  Outcome outcome;
  outcome.exit_code = RunCommand(FacefitBinary() + " " + arguments, &outcome.output);
  return outcome;
}

std::string SourceDir() { return FACEFIT_SOURCE_DIR; }

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

}  // namespace facefit::testing
