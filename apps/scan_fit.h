#pragma once
// One scan's alignment and fit as `facefit fit` runs it, shared by `fit` and `batch`: SICP (or a
// given pose), the pose refinement, the shell fit, its verdict, and the metrics JSON.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "facefit/geometry/sim3.h"
#include "facefit/mesh/mesh.h"
#include "facefit/pipeline/align.h"
#include "facefit/pipeline/fit.h"
#include "facefit/pipeline/pose_refine.h"

namespace facefit::app {

struct ScanFitOptions {
  ShellFitOptions fit;
  SicpOptions sicp;
  PoseRefineOptions refine;
  // The pose to fit from instead of aligning (--transform), and where it came from (a file
  // name for the metrics). Default none.
  const Sim3* given_pose = nullptr;
  std::string given_pose_source;
  // The similarity SICP starts from instead of its search (the landmarks'). Default none.
  std::optional<Sim3> landmark_start;
  // Fit from the alignment's stretched pose (AlignResult::stretched; FitSession's stretched
  // constructor) when it has one and no refinement round replaced it. Default false: on
  // bench-align's 32 whole heads the pose penalty median falls from 0.22 to 0.16 mm, but face-only
  // scans fit worse (MeshMonk's SIMPOP faces 1.13 -> 1.66 mm, captures 2.85 -> 3.01 median),
  // where the stretches are read off a part of the template's extent.
  bool stretched_rest = false;
  // Print what `facefit fit` prints. Default true.
  bool print = true;
};

struct ScanFit {
  // The alignment; after refinement its scan_from_template is the pose the fit started from.
  AlignResult align;
  RefinedFitResult run;
  nlohmann::json alignment;  // The metrics' "alignment" object.
  nlohmann::json verdict;    // VerdictJson of the fit.
};

// The scan's landmarks from `file` (scan frame, a format ReadLandmarkPositions reads), one per
// template vertex in `template_vertices`, into `options`: the fit's soft constraints and their
// similarity as the alignment's start. Throws InputError naming the file and both counts when
// the counts differ.
void UseScanLandmarks(const Mesh& template_mesh, const std::vector<int>& template_vertices,
                      const std::string& file, ScanFitOptions* options);

// The pose a fit from `align` starts from: its stretched pose with `stretched_rest`
// (ScanFitOptions::stretched_rest), else its similarity.
StretchedSimilarity FitRestPose(const AlignResult& align, bool stretched_rest);

// Aligns (unless options.given_pose), refines the pose and fits; with options.print, prints what
// `facefit fit` prints: the alignment line, the stage table, the verdict.
ScanFit AlignAndFitScan(const Mesh& template_mesh, const Mesh& scan, const ScanFitOptions& options);

// The metrics JSON of `fit --out_metrics` (texture and landmark entries are the caller's).
nlohmann::json ScanFitMetrics(const ScanFit& result, const ScanFitOptions& options,
                              const std::string& template_path, const std::string& scan_path,
                              const Mesh& template_mesh, const Mesh& scan);

// This process's peak resident memory so far, MB.
double PeakMemoryMb();

}  // namespace facefit::app
