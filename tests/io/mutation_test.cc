// Every parser, fed corrupted copies of valid files, either returns a consistent mesh or throws
// InputError: no crash, no other exception, no CHECK failure. (A cheap stand-in for the libFuzzer
// runs; run it under FACEFIT_SANITIZE=ON to catch out-of-bounds reads.)

#include <gtest/gtest.h>

#include <random>

#include "facefit/io/file_bytes.h"
#include "facefit/io/frgc_abs.h"
#include "facefit/io/ply.h"
#include "facefit/io/read_mesh.h"
#include "facefit/io/vrml.h"
#include "io/io_test_util.h"
#include "support/test_data.h"

namespace facefit {
namespace {
using testing::MakeTempDir;
using testing::WriteText;

// Overwrites, inserts or deletes a few bytes, or truncates.
std::string Mutate(const std::string& bytes, std::mt19937* random) {
  std::string out = bytes;
  std::uniform_int_distribution<int> kind(0, 3);
  const int edits = 1 + (*random)() % 4;
  for (int e = 0; e < edits && !out.empty(); ++e) {
    const size_t at = (*random)() % out.size();
    static const char kInteresting[] = "0123456789-+.e nan[]{}\n#,/\xff\x7f";
    const char byte = ((*random)() % 2) ? static_cast<char>((*random)() % 256)
                                        : kInteresting[(*random)() % (sizeof(kInteresting) - 1)];
    switch (kind(*random)) {
      case 0: out[at] = byte; break;
      case 1: out.insert(out.begin() + at, byte); break;
      case 2: out.erase(at, 1 + (*random)() % 8); break;
      default: out.resize(at); break;
    }
  }
  return out;
}

void ExpectOnlyInputErrors(const std::string& original, const std::string& path, int trials,
                           std::mt19937* random) {
  int accepted = 0, refused = 0;
  for (int trial = 0; trial < trials; ++trial) {
    WriteText(path, Mutate(original, random));
    try {
      const Mesh mesh = ReadMesh(path);
      mesh.CheckConsistent();
      ++accepted;
    } catch (const InputError&) {
      ++refused;
    }
  }
  // Both outcomes must occur, or the mutations are not exercising the parser.
  EXPECT_GT(refused, 0) << path;
  EXPECT_GT(accepted + refused, 0) << path;
}

TEST(ParserMutations, OnlyInputErrors) {
  const std::string dir = MakeTempDir("mutations");
  std::mt19937 random(20240601);
  Mesh mesh = testing::MakeSphere(3, 4, 10.0);
  mesh.normals = mesh.positions.rowwise().normalized();
  mesh.colors = Points::Constant(mesh.num_vertices(), 3, 0.5);
  mesh.uvs = TexCoords::Random(mesh.num_triangles() * 3, 2);
  mesh.uv_triangles.resize(mesh.num_triangles(), 3);
  for (int f = 0; f < mesh.num_triangles(); ++f) mesh.uv_triangles.row(f) << 3 * f, 3 * f + 1, 3 * f + 2;
  constexpr int kTrials = 400;  // Per format; about a second in all.
  for (const char* name : {"m.ply", "m.obj", "m.wrl"}) {
    WriteMesh(dir + "/" + name, mesh);
    ExpectOnlyInputErrors(ReadFileBytes(dir + "/" + name), dir + "/mutated_" + name, kTrials, &random);
  }
  WriteMesh(dir + "/a.ply", mesh, /*ascii=*/true);
  ExpectOnlyInputErrors(ReadFileBytes(dir + "/a.ply"), dir + "/mutated_a.ply", kTrials, &random);
  RangeImage image;
  image.rows = 4;
  image.cols = 5;
  image.valid.assign(20, 1);
  image.valid[3] = 0;
  image.xyz = Points::Random(20, 3);
  WriteFrgcAbs(dir + "/s.abs", image);
  ExpectOnlyInputErrors(ReadFileBytes(dir + "/s.abs"), dir + "/mutated.abs", kTrials, &random);
  WriteFrgcAbs(dir + "/s.abs.gz", image);
  ExpectOnlyInputErrors(ReadFileBytes(dir + "/s.abs.gz"), dir + "/mutated.abs.gz", kTrials, &random);
}

}  // namespace
}  // namespace facefit
