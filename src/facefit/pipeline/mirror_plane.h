#pragma once
// Bilateral symmetry of a face surface: the plane whose reflection maps the surface onto itself.
// A face is close to mirror symmetric, and so is a face template; an anisotropic head (wider,
// longer, deeper than the template) keeps its mirror plane. So the plane pins what a surface
// match of another person's face gets wrong most (align.h's SICP turns a few degrees about the
// vertical): yaw, roll and the left-right offset.
//
//   FitMirrorPlane(surface, points, normals, start) -> plane
//
// Mirrored ICP: reflect the points across the current plane, pair every reflected point with
// its closest point on the surface (rejected beyond a distance, across 60 degrees of normals,
// or on the surface's boundary, as correspond/pairs.h), take the rigid motion M that best maps
// the reflected points onto their pairs (point-to-plane; solvers/closed_form/umeyama.h), so that
// M o reflect maps the surface onto itself; its nearest reflection is the new plane. Repeat.
// Positions in the surface's frame and units.

#include <Eigen/Core>

#include "facefit/geometry/closest_point.h"
#include "facefit/mesh/mesh.h"

namespace facefit {

// The points x with normal . x = offset.
struct MirrorPlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();  // Unit.
  double offset = 0.0;

  Eigen::Vector3d Reflect(const Eigen::Vector3d& x) const {
    return x - 2.0 * (normal.dot(x) - offset) * normal;
  }
  Eigen::Matrix3d Linear() const {
    return Eigen::Matrix3d::Identity() - 2.0 * normal * normal.transpose();
  }
  Points Reflect(const Points& points) const;            // Every row.
  Points ReflectDirections(const Points& directions) const;  // Every row, by Linear().
};

struct MirrorPlaneOptions {
  // Reject pairs farther than this (surface units, > 0). No default: it depends on the unit
  // (Align passes 0.05 of the template size).
  double max_distance = 0.0;
  // Most mirrored-ICP iterations, >= 1. Default 10.
  int max_iterations = 10;
  // Stop when the normal turns by less than this (degrees) and the offset moves by less than
  // this fraction of max_distance in one iteration, >= 0. Default 0.01.
  double tolerance = 0.01;

  // Throws InputError naming the field when a value is out of range.
  void Check() const;
};

struct MirrorPlaneResult {
  MirrorPlane plane;
  // At the final plane: RMS distance of the accepted reflected points from the surface (surface
  // units) and the fraction of `points` accepted.
  double rms = 0.0;
  double accepted_fraction = 0.0;
  int iterations = 0;
  // false when too few pairs were accepted for a rigid solve (the plane is then `start`).
  bool usable = false;
};

// `points` (#P by 3) and their unit `normals` (#P by 3) sample the part of `surface` whose
// symmetry counts (e.g. the scan around the aligned template); `start` is the first plane.
MirrorPlaneResult FitMirrorPlane(const SurfaceIndex& surface, const Points& points,
                                 const Points& normals, const MirrorPlane& start,
                                 const MirrorPlaneOptions& options);

// The mirror plane of a face template (template frame): started from the plane through the
// centroid normal to each principal axis, the best of the three after FitMirrorPlane on the
// template's own surface, over every k-th vertex so that at most `max_points` take part (0: all).
// `surface` indexes `template_mesh`.
MirrorPlaneResult TemplateMirrorPlane(const Mesh& template_mesh, const SurfaceIndex& surface,
                                      int max_points);

}  // namespace facefit
