// Writes the seed corpora of the fuzz targets: small valid files of every format, made with our
// own writers where we have one (so the seeds follow the layouts our readers are written for) and
// by hand for the variants our writers never produce (big-endian PLY, polygons, DEF/USE, ...).
//
// Usage: make_fuzz_seeds OUT_DIR   (writes OUT_DIR/<parser>/<seed>, <parser> as in parse_input.h)

#include <stb_image_write.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "facefit/io/file_bytes.h"
#include "facefit/io/frgc_abs.h"
#include "facefit/io/image.h"
#include "facefit/io/landmarks.h"
#include "facefit/io/obj.h"
#include "facefit/io/ply.h"
#include "facefit/io/transform_json.h"
#include "facefit/io/vrml.h"
#include "facefit/util/atomic_file.h"

namespace facefit {
namespace {

namespace fs = std::filesystem;

// A 3 x 2 grid of squares (12 vertices, 12 triangles) in the z = 0 plane, bent a little in z.
Mesh SmallGrid() {
  constexpr int kColumns = 4, kRows = 3;
  Mesh mesh;
  mesh.positions.resize(kColumns * kRows, 3);
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kColumns; ++c) {
      mesh.positions.row(r * kColumns + c) << c * 1.5, r * 1.25, 0.1 * c * r;
    }
  }
  mesh.triangles.resize(2 * (kColumns - 1) * (kRows - 1), 3);
  int f = 0;
  for (int r = 0; r + 1 < kRows; ++r) {
    for (int c = 0; c + 1 < kColumns; ++c) {
      const int a = r * kColumns + c, b = a + 1, d = a + kColumns, e = d + 1;
      mesh.triangles.row(f++) << a, b, e;
      mesh.triangles.row(f++) << a, e, d;
    }
  }
  return mesh;
}

// The grid with every per-vertex attribute and a texture name.
Mesh AttributedGrid() {
  Mesh mesh = SmallGrid();
  const int n = mesh.num_vertices();
  mesh.normals = Points::Zero(n, 3);
  mesh.normals.col(2).setOnes();
  mesh.colors.resize(n, 3);
  mesh.uvs.resize(n, 2);
  for (int v = 0; v < n; ++v) {
    mesh.colors.row(v) << (v % 3) / 2.0, (v % 5) / 4.0, 0.25;
    mesh.uvs.row(v) << mesh.positions(v, 0) / 4.5, mesh.positions(v, 1) / 2.5;
  }
  return mesh;
}

// The grid with per-corner UVs (a seam: every triangle its own UV corners).
Mesh SeamGrid(const std::string& texture_path) {
  Mesh mesh = SmallGrid();
  const int m = mesh.num_triangles();
  mesh.uvs.resize(3 * m, 2);
  mesh.uv_triangles.resize(m, 3);
  for (int f = 0; f < m; ++f) {
    for (int k = 0; k < 3; ++k) {
      mesh.uvs.row(3 * f + k) << (f + k) / (3.0 * m), k / 3.0;
      mesh.uv_triangles(f, k) = 3 * f + k;
    }
  }
  mesh.texture_path = texture_path;
  return mesh;
}

void WriteText(const fs::path& path, const std::string& text) {
  WriteFileAtomically(path.string(), text, /*binary=*/true);
}

template <typename T>
void AppendBigEndian(std::string* out, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  for (size_t i = 0; i < sizeof(T); ++i) out->push_back(raw[sizeof(T) - 1 - i]);
}

void PlySeeds(const fs::path& dir, const fs::path& scratch) {
  WritePly((dir / "plain_binary.ply").string(), SmallGrid());
  WritePly((dir / "plain_ascii.ply").string(), SmallGrid(), /*ascii=*/true);
  WritePly((dir / "attributes_binary.ply").string(), AttributedGrid());
  WritePly((dir / "attributes_ascii.ply").string(), AttributedGrid(), /*ascii=*/true);
  const std::string texture = (scratch / "texture.png").string();
  WritePly((dir / "corner_uvs_binary.ply").string(), SeamGrid(texture));
  WritePly((dir / "corner_uvs_ascii.ply").string(), SeamGrid(texture), /*ascii=*/true);
  // Big endian, float positions, a skipped property and element, uchar colours, a quad.
  std::string big =
      "ply\nformat binary_big_endian 1.0\ncomment TextureFile face texture.png\n"
      "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "property float confidence\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
      "element face 1\nproperty list uchar uint vertex_indices\n"
      "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n";
  const float corners[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (const auto& corner : corners) {
    AppendBigEndian(&big, corner[0]);
    AppendBigEndian(&big, corner[1]);
    AppendBigEndian(&big, 0.5f);
    AppendBigEndian(&big, 0.9f);
    big += "\x10\x80\xff";
  }
  big.push_back(4);
  for (std::uint32_t v = 0; v < 4; ++v) AppendBigEndian(&big, v);
  AppendBigEndian(&big, std::int32_t{0});
  AppendBigEndian(&big, std::int32_t{2});
  WriteText(dir / "big_endian_quad.ply", big);
  // ASCII with other spellings: vertex_index, diffuse colours, s t coordinates, a pentagon.
  WriteText(dir / "spellings_ascii.ply",
            "ply\nformat ascii 1.0\nobj_info generated\nelement vertex 5\n"
            "property double x\nproperty double y\nproperty double z\nproperty ushort diffuse_red\n"
            "property ushort diffuse_green\nproperty ushort diffuse_blue\nproperty float s\n"
            "property float t\nelement face 2\nproperty list int int vertex_index\n"
            "property list uchar float texcoord\nend_header\n"
            "0 0 0 65535 0 0 0 0\n1 0 0 0 65535 0 1 0\n1.5 1 0 0 0 65535 1 1\n"
            "0.5 1.5 0.25 100 100 100 0.5 1\n-0.5 1 0 0 0 0 0 1\n"
            "5 0 1 2 3 4 10 0 0 1 0 1 1 0.5 1 0 1\n3 0 2 4 0\n");
}

void ObjSeeds(const fs::path& dir, const fs::path& scratch) {
  WriteObj((dir / "plain.obj").string(), SmallGrid());
  WriteObj((dir / "attributes.obj").string(), AttributedGrid());
  // WriteObj also writes "<stem>.mtl" beside a textured mesh; only the .obj is a seed.
  WriteObj((scratch / "corner_uvs.obj").string(), SeamGrid((scratch / "texture.png").string()));
  fs::copy_file(scratch / "corner_uvs.obj", dir / "corner_uvs.obj",
                fs::copy_options::overwrite_existing);
  WriteText(dir / "polygons_relative.obj",
            "# quads, negative indices, groups, v/vt/vn and v//vn corners\nmtllib input.mtl\n"
            "o face\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0 1.0\nv 0.5 0.5 1\n"
            "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1 0\nvn 0 0 1\nvn 0 0.6 0.8\n"
            "g front\nusemtl skin\nf 1/1/1 2/2/1 3/3/1 4/4/1\ng top\n"
            "f -1//2 -2//2 -3//2\ns 1\nf 1 2 5\nl 1 2\n");
}

// A 4 x 5 range image with invalid pixels and a depth jump.
RangeImage SmallRangeImage() {
  RangeImage image;
  image.rows = 4;
  image.cols = 5;
  image.valid.assign(20, 1);
  image.valid[0] = 0;
  image.valid[13] = 0;
  image.xyz.resize(20, 3);
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) {
      const double depth = (r == 3 && c == 4) ? -900.0 : -1000.0 + 0.5 * c;
      image.xyz.row(r * image.cols + c) << 0.7 * c, -0.7 * r, depth;
    }
  }
  return image;
}

void AbsSeeds(const fs::path& dir, const fs::path& gz_dir) {
  WriteFrgcAbs((dir / "small.abs").string(), SmallRangeImage());
  WriteText(dir / "one_pixel.abs", "1 rows\n1 columns\npixels (flag X Y Z):\n1\n2.5\n-3\n-999\n");
  WriteText(dir / "all_invalid.abs",
            "2 rows\n2 columns\npixels (flag X Y Z):\n0 0 0 1\n-999999 -999999 -999999 "
            "-999999\n-999999 -999999 -999999 -999999\n-999999 -999999 -999999 -999999\n");
  WriteFrgcAbs((gz_dir / "small.abs.gz").string(), SmallRangeImage());
  WriteText(gz_dir / "one_pixel.abs.gz",
            GzipCompress("1 rows\n1 columns\npixels (flag X Y Z):\n1\n2.5\n-3\n-999\n"));
  // Two concatenated gzip members, as `cat a.gz b.gz` makes.
  WriteText(gz_dir / "two_members.abs.gz",
            GzipCompress("1 rows\n2 columns\npixels (flag X Y Z):\n1 1\n") +
                GzipCompress("0 1\n0 0\n-5 -5\n"));
}

void VrmlSeeds(const fs::path& dir, const fs::path& scratch) {
  WriteVrml((dir / "plain.wrl").string(), SmallGrid());
  WriteVrml((dir / "attributes.wrl").string(), AttributedGrid());
  WriteVrml((dir / "corner_uvs.wrl").string(), SeamGrid((scratch / "texture.png").string()));
  WriteText(dir / "bu3dfe_like.wrl",
            "#VRML V2.0 utf8\n# two shapes, DEF/USE, a quad, comments, commas\n"
            "Transform { children [\n"
            "Shape { appearance Appearance { texture ImageTexture { url \"face.bmp\" } }\n"
            "  geometry IndexedFaceSet { ccw TRUE solid FALSE\n"
            "    coord DEF co Coordinate { point [ 0 0 0, 1 0 0, 1 1 0, 0 1 0 ] }\n"
            "    texCoord DEF tc TextureCoordinate { point [ 0 0, 1 0, 1 1, 0 1 ] }\n"
            "    coordIndex [ 0, 1, 2, 3, -1 ]\n    texCoordIndex [ 0 1 2 3 -1 ] } }\n"
            "Shape { geometry IndexedFaceSet {\n    coord USE co\n    texCoord USE tc\n"
            "    color Color { color [ 1 0 0, 0 1 0, 0 0 1, 1 1 1 ] }\n"
            "    coordIndex [ 0 2 3 -1 ] texCoordIndex [ 0 2 3 -1 ] } }\n] }\n");
}

void LandmarkSeeds(const fs::path& root) {
  WriteText(root / "bnd" / "bu3dfe.bnd",
            "0 -30.5 20.25 50\n1 30.5 20.25 50.5\n2 0 -10 70\n3 -20 -40 45\n");
  WriteText(root / "bnd" / "comments_no_index.bnd",
            "# landmarks without an index column\n\n1.5 2.5 3.5\r\n-1e2,2e-3,0\n7 8 9 # nose\n");
  Points positions(3, 3);
  positions << -30.5, 20.25, 50, 30.5, 20.25, 50.5, 0.1, -1e-3, 1e3;
  WriteLandmarkCsv((root / "landmark_csv" / "written.csv").string(), positions);
  WriteText(root / "landmark_csv" / "header_semicolons.csv",
            "x;y;z\n1;2;3\n4.5 ; -6 ; 7e1\n\n8\t9\t10\r\n");
  WriteVertexIndexList((root / "index_list" / "written.txt").string(), {0, 5, 17, 42, 67});
  WriteText(root / "index_list" / "comments.txt", "# 68 landmarks\n0\n\n  12 # chin\n67\r\n");
}

void ImageSeeds(const fs::path& dir) {
  for (int channels = 1; channels <= 4; ++channels) {
    Image image(5, 3, channels);
    for (size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = static_cast<uint8_t>(i * 37);
    WritePng((dir / ("rgb" + std::to_string(channels) + ".png")).string(), image);
  }
  // FRGC photos are binary PPM; textures of other data sets are JPEG or BMP.
  std::string ppm = "P6\n# FRGC-like\n4 2\n255\n";
  for (int i = 0; i < 4 * 2 * 3; ++i) ppm.push_back(static_cast<char>(i * 11));
  WriteText(dir / "photo.ppm", ppm);
  WriteText(dir / "grey.pgm", "P5 3 2 255\n\x01\x02\x03\x04\x05\x06");
  Image image(8, 8, 3);
  for (size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = static_cast<uint8_t>(i * 13);
  auto to_file = [](void* context, void* data, int size) {
    static_cast<std::string*>(context)->append(static_cast<const char*>(data), size);
  };
  std::string bytes;
  stbi_write_jpg_to_func(to_file, &bytes, 8, 8, 3, image.pixels.data(), /*quality=*/90);
  WriteText(dir / "texture.jpg", bytes);
  bytes.clear();
  stbi_write_bmp_to_func(to_file, &bytes, 8, 8, 3, image.pixels.data());
  WriteText(dir / "texture.bmp", bytes);
  bytes.clear();
  stbi_write_tga_to_func(to_file, &bytes, 8, 8, 3, image.pixels.data());
  WriteText(dir / "texture.tga", bytes);
}

void TransformSeeds(const fs::path& dir) {
  WriteSim3Json((dir / "identity.json").string(), Sim3::Identity());
  Sim3 transform;
  transform.scale = 0.1;
  transform.rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  transform.translation << 10.5, -3, 1200;
  WriteSim3Json((dir / "scan_from_template.json").string(), transform,
                {{"converged", true}, {"rms_history", {3.5, 1.25, 1.0}}, {"note", "seed"}});
}

}  // namespace
}  // namespace facefit

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  if (argc != 2) {
    std::cerr << "Usage: " << argv[0] << " OUT_DIR\n";
    return 2;
  }
  const fs::path root(argv[1]);
  const fs::path scratch = root / "scratch";
  for (const char* name : {"ply", "obj", "frgc_abs", "frgc_abs_gz", "vrml", "bnd", "landmark_csv",
                           "index_list", "image", "transform_json", "scratch"}) {
    facefit::MakeDirectories((root / name).string());
  }
  facefit::PlySeeds(root / "ply", scratch);
  facefit::ObjSeeds(root / "obj", scratch);
  facefit::AbsSeeds(root / "frgc_abs", root / "frgc_abs_gz");
  facefit::VrmlSeeds(root / "vrml", scratch);
  facefit::LandmarkSeeds(root);
  facefit::ImageSeeds(root / "image");
  facefit::TransformSeeds(root / "transform_json");
  fs::remove_all(scratch);
  std::cout << "make_fuzz_seeds: wrote the seed corpora under " << root.string() << "\n";
  return 0;
}
