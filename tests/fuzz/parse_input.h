#pragma once
// One entry point per parser for the fuzz targets (tests/fuzz/*_fuzzer.cc) and for the regression
// test that replays their findings (tests/io/fuzz_regression_test.cc).
//
// The contract under test: any byte string either parses into a sound result or throws
// InputError. A sound result is CHECKed here (consistent mesh, finite values, indices in range,
// proper rotation), so a parser that returns garbage aborts like a crash would. Any other
// exception escapes, which libFuzzer reports as a crash (the command line would exit 1, "internal
// failure", for what is a user's bad file).

#include <glog/logging.h>
#include <stdlib.h>

#include <cmath>
#include <cstdio>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "facefit/io/frgc_abs.h"
#include "facefit/io/image.h"
#include "facefit/io/landmarks.h"
#include "facefit/io/obj.h"
#include "facefit/io/ply.h"
#include "facefit/io/transform_json.h"
#include "facefit/io/vrml.h"
#include "facefit/mesh/mesh.h"
#include "facefit/util/errors.h"

namespace facefit::fuzz {

// A private directory for this process's input files, created on first use and removed at exit.
// Readers that take a path (OBJ with its .mtl lookup, .abs with its photo lookup, stb) get the
// bytes through a real file in it, so they see exactly what a user's file would give them.
inline const std::string& InputDir() {
  static const std::string dir = [] {
    std::string pattern = (std::filesystem::temp_directory_path() / "facefit-fuzz-XXXXXX").string();
    CHECK(mkdtemp(pattern.data()) != nullptr) << "cannot create a temporary directory";
    static std::string for_exit = pattern;
    std::atexit([] {
      std::error_code ignored;
      std::filesystem::remove_all(for_exit, ignored);
    });
    return pattern;
  }();
  return dir;
}

// Writes `bytes` to InputDir()/`filename` (replacing the previous input) and returns the path.
inline std::string WriteInput(const std::string& bytes, const std::string& filename) {
  const std::string path = InputDir() + "/" + filename;
  // A fresh file rather than a truncated one: ext4 flushes a file rewritten through O_TRUNC on
  // close (its auto_da_alloc rule), which costs milliseconds per input.
  std::remove(path.c_str());
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  CHECK(out) << "cannot write the fuzz input " << path;
  return path;
}

template <typename Matrix>
void CheckFinite(const Matrix& values, const char* what) {
  CHECK(values.allFinite()) << what << " holds a NaN or infinite value";
}

// What every mesh reader promises about a mesh it returns.
inline void CheckSoundMesh(const Mesh& mesh) {
  mesh.CheckConsistent();
  CheckFinite(mesh.positions, "positions");
  CheckFinite(mesh.normals, "normals");
  CheckFinite(mesh.colors, "colors");
  CheckFinite(mesh.uvs, "uvs");
}

inline void ParsePlyInput(const std::string& bytes) {
  CheckSoundMesh(ParsePly(bytes, InputDir() + "/input.ply"));
}

inline void ParseObjInput(const std::string& bytes) {
  CheckSoundMesh(ReadObj(WriteInput(bytes, "input.obj")));
}

inline void CheckSoundRangeMesh(const Mesh& mesh) {
  CheckSoundMesh(mesh);
  CHECK_EQ(mesh.pixels.rows(), mesh.num_vertices()) << "a range-image vertex without its pixel";
}

inline void ParseFrgcAbsInput(const std::string& bytes) {
  CheckSoundRangeMesh(ReadFrgcAbsMesh(WriteInput(bytes, "input.abs")));
}

// The same reader through a .abs.gz name: gzip detection, inflation and its limits.
inline void ParseFrgcAbsGzInput(const std::string& bytes) {
  CheckSoundRangeMesh(ReadFrgcAbsMesh(WriteInput(bytes, "input.abs.gz")));
}

inline void ParseVrmlInput(const std::string& bytes) {
  CheckSoundMesh(ParseVrml(bytes, InputDir() + "/input.wrl"));
}

inline void ParseBndInput(const std::string& bytes) {
  const BndLandmarks landmarks = ReadBnd(WriteInput(bytes, "input.bnd"));
  CHECK_EQ(static_cast<size_t>(landmarks.positions.rows()), landmarks.ids.size());
  CHECK_GT(landmarks.ids.size(), 0u) << "an empty landmark set returned without an error";
  CheckFinite(landmarks.positions, "landmark positions");
}

inline void ParseLandmarkCsvInput(const std::string& bytes) {
  const Points positions = ReadLandmarkCsv(WriteInput(bytes, "input.csv"));
  CHECK_GT(positions.rows(), 0) << "an empty landmark set returned without an error";
  CheckFinite(positions, "landmark positions");
}

inline void ParseIndexListInput(const std::string& bytes) {
  const std::vector<int> indices = ReadVertexIndexList(WriteInput(bytes, "input.txt"));
  CHECK(!indices.empty()) << "an empty index list returned without an error";
  for (int index : indices) CHECK_GE(index, 0);
  // A list is checked against the template it indexes; any vertex count must give a clean answer.
  CheckIndicesInRange(indices, 68, "input.txt");
}

inline void ParseImageInput(const std::string& bytes) {
  const std::string path = WriteInput(bytes, "input.img");
  // Decoding a megapixel image takes about a second under the sanitizers, and a few hundred bytes
  // of JPEG, TGA or PNM can claim one: left to itself the fuzzer drifts to such inputs and runs
  // at 35 inputs a second. So only images of up to 256 x 256 pixels are decoded (the same decoder
  // loops); the header check at ReadImage's size limit, and everything beyond it, is still run.
  constexpr long long kMaxDecodedPixels = 1 << 16;
  int width = 0, height = 0, channels = 0;
  if (ReadImageInfo(path, &width, &height, &channels)) {
    const long long pixels = static_cast<long long>(width) * height;
    if (pixels > kMaxDecodedPixels && pixels <= kMaxImagePixels) return;
  }
  const Image image = ReadImage(path);
  CHECK_GT(image.width, 0);
  CHECK_GT(image.height, 0);
  CHECK(image.channels >= 1 && image.channels <= 4) << image.channels << " channels";
  CHECK_EQ(image.pixels.size(), static_cast<size_t>(image.width) * image.height * image.channels);
}

inline void ParseTransformJsonInput(const std::string& bytes) {
  const Sim3 transform = ReadSim3Json(WriteInput(bytes, "input.json"));
  CHECK(std::isfinite(transform.scale) && transform.scale > 0) << "scale " << transform.scale;
  CheckFinite(transform.rotation, "rotation");
  CheckFinite(transform.translation, "translation");
  // The reader's tolerance, with room for the rounding of the check itself.
  constexpr double kRotationTolerance = 2 * kRotationJsonTolerance;
  CHECK_LE((transform.rotation.transpose() * transform.rotation - Eigen::Matrix3d::Identity())
               .cwiseAbs()
               .maxCoeff(),
           kRotationTolerance);
  CHECK_NEAR(transform.rotation.determinant(), 1.0, kRotationTolerance);
}

struct Parser {
  const char* name;  // Also the folder of its regression inputs: tests/fuzz/regressions/<name>/.
  void (*parse)(const std::string& bytes);
};

// Every parser under fuzzing; <name>_fuzzer.cc runs entry <name>.
inline const std::vector<Parser>& Parsers() {
  static const std::vector<Parser> parsers = {
      {"ply", &ParsePlyInput},
      {"obj", &ParseObjInput},
      {"frgc_abs", &ParseFrgcAbsInput},
      {"frgc_abs_gz", &ParseFrgcAbsGzInput},
      {"vrml", &ParseVrmlInput},
      {"bnd", &ParseBndInput},
      {"landmark_csv", &ParseLandmarkCsvInput},
      {"index_list", &ParseIndexListInput},
      {"image", &ParseImageInput},
      {"transform_json", &ParseTransformJsonInput},
  };
  return parsers;
}

// The libFuzzer body shared by every target: parse, accept InputError, let anything else escape.
inline int RunOneInput(void (*parse)(const std::string&), const std::uint8_t* data, size_t size) {
  static const bool quiet = [] {
    FLAGS_minloglevel = google::GLOG_ERROR;  // Warnings of bad inputs would flood the output.
    return true;
  }();
  (void)quiet;
  try {
    parse(std::string(reinterpret_cast<const char*>(data), size));
  } catch (const InputError&) {
    // The expected answer to a bad file.
  }
  return 0;
}

}  // namespace facefit::fuzz
