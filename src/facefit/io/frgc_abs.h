#pragma once
// FRGC range images (.abs, optionally gzipped .abs.gz) and their triangulation into a mesh.
//
// File layout: three header lines "R rows", "C columns", "pixels (flag X Y Z):", then R*C flags
// (1 valid, 0 invalid), R*C X values, R*C Y values, R*C Z values, each block row-major from the
// top row. Invalid pixels hold -999999 in X, Y and Z. Numbers are separated by any whitespace
// (line breaks carry no meaning). Coordinates are in the scanner's units (millimetres for FRGC).

#include <cstdint>
#include <string>
#include <vector>

#include "facefit/mesh/mesh.h"

namespace facefit {

// A structured range scan: one 3D point per pixel of a rows x cols grid.
struct RangeImage {
  int rows = 0;
  int cols = 0;
  // rows*cols flags, row-major from the top row; nonzero = the pixel holds a measured point.
  std::vector<std::uint8_t> valid;
  // rows*cols by 3 positions, row-major from the top row (pixel (r, c) is row r*cols + c).
  // Values of invalid pixels are ignored (written as -999999).
  Points xyz;

  int num_pixels() const { return rows * cols; }
  // Programmer-error check that valid and xyz are sized rows*cols.
  void CheckConsistent() const;
};

// Reads a .abs or .abs.gz file (gzip detected by its magic bytes; a name ending in .gz whose
// content is not gzip is an InputError). Throws InputError on a malformed header, a count that
// disagrees with the header, a non-finite value or a flag other than 0/1, naming the file and the
// number's position. Decompressed text is capped at 1 GiB.
RangeImage ReadFrgcAbs(const std::string& path);

// Writes the layout ReadFrgcAbs takes, atomically; gzipped when the path ends in .gz.
void WriteFrgcAbs(const std::string& path, const RangeImage& image);

struct RangeTriangulationOptions {
  // A triangle is dropped when any of its edges is longer than this many times the median
  // distance between 4-neighbour valid pixels, which cuts the mesh at depth discontinuities
  // (silhouettes, hair, the nose side seen edge-on). A diagonal of a square block is sqrt(2)
  // times the spacing, so values below ~1.5 drop regular triangles. Default 4. Must be > 1.5.
  double max_edge_factor = 4.0;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
};

// Triangulates every 2x2 block of pixels: two triangles when all four pixels are valid, one when
// exactly three are, none otherwise; triangles with an edge over the depth-jump threshold are
// dropped. Block (r, c) with corners a = (r, c), b = (r, c+1), e = (r+1, c), d = (r+1, c+1) gives
// triangles (a, e, b) and (b, e, d); with one corner missing, the other three in the cyclic order
// a, e, d, b. So normals point to +Z when X grows along columns and Y shrinks down the rows
// (FRGC's camera frame: camera at the origin looking along -Z, normals facing the camera).
// Only valid pixels become vertices, in row-major pixel order; mesh.pixels holds each vertex's
// (row, column). Units are those of image.xyz.
Mesh RangeImageToMesh(const RangeImage& image, const RangeTriangulationOptions& options = {});

// Reads a .abs/.abs.gz scan as a mesh. When a companion colour photo exists (see
// FindFrgcCompanionImage), sets per-vertex colours and UVs from it (the photo may have another
// resolution than the range image; pixels map by scaling) and sets texture_path.
Mesh ReadFrgcAbsMesh(const std::string& path, const RangeTriangulationOptions& options = {});

// The colour photo of an FRGC scan: "<stem>.ppm" beside the file (stem = name without .abs or
// .abs.gz), else a .ppm in the same folder whose stem differs from it in exactly one digit
// (FRGC numbers the photo one above or below the range image). Empty when none exists.
std::string FindFrgcCompanionImage(const std::string& abs_path);

}  // namespace facefit
