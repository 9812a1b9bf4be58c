#pragma once
// The pipeline side of the run report (render/report.h): writes an in-memory alignment and fit
// into a run directory in the report's convention, and makes the figures that need in-memory
// results (the Figure 1 insets at the start and final pose, the map of rejected pairs).
//
// Typical use, after Align and Fit:
//   WriteAlignRun(dir, template_mesh, align);
//   WriteFitRun(dir, fit);
//   AppendFigures(dir, MakeAlignFigures(dir, template_mesh, scan, align, options));
//   AppendFigures(dir, MakeFitFigures(dir, scan, fit, frame, options));
//   WriteRunReport(dir, ReportOptions());

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "facefit/mesh/mesh.h"
#include "facefit/pipeline/align.h"
#include "facefit/pipeline/fit.h"
#include "facefit/render/mesh_pictures.h"
#include "facefit/render/report.h"

namespace facefit {

// align.json: the transform's "scale", "rotation", "translation" at the top level (layout of
// io/transform_json.h), "initial_scan_from_template", "rms_history", "history" (per iteration:
// rms, accepted, pairs, scale, rotation_step_deg), "iterations", "converged", "warning",
// "seconds", "index_seconds", "search_seconds", "inlier_fraction", "template_radius",
// "hypotheses", "stretch" (StretchJson). Lengths in scan units.
nlohmann::json AlignResultToJson(const AlignResult& result);

// The stretch step's pose (AlignResult::stretched): "axes" (three unit vectors, template frame)
// and "stretches" (the scale along each, over the nearest similarity's scale).
nlohmann::json StretchJson(const AlignResult& result);

// fit.json: "stages" (per stage: stage, ks, kb, kc, iterations, rms, accepted_fraction, energy,
// shell_energy, fit_energy, seconds, solver_iterations), "rms", "accepted_fraction",
// "initial_rms", "initial_accepted_fraction", "energy", "iterations", "template_size", "seconds",
// "setup_seconds", "pair_seconds", "solve_seconds", "solver", "energy_name". Lengths in scan
// units.
nlohmann::json FitResultToJson(const FitResult& result);

// D/align.json and D/aligned.obj (the template moved by the result; normals dropped, the
// report recomputes them).
void WriteAlignRun(const std::string& run_dir, const Mesh& template_mesh, const AlignResult& result);

// D/fit.json (with `verdict` under "verdict" unless it is null), D/fitted.obj,
// D/pair_status.txt (each vertex's final pair status, PairStatusName) and, when the
// stages kept their positions (ShellFitOptions::keep_stage_positions), D/stages/stage_NN.obj in
// the fitted mesh's topology.
void WriteFitRun(const std::string& run_dir, const FitResult& result,
                 const nlohmann::json& verdict = nlohmann::json());

// D/flags.txt: one "--name=value" line per entry (the flagfile form, so the run can be redone).
void WriteRunFlags(const std::string& run_dir,
                   const std::vector<std::pair<std::string, std::string>>& flags);

// D/truth.json of a synthetic run: the true scan_from_template and the face width (scan units).
void WriteRunTruth(const std::string& run_dir, const Sim3& true_scan_from_template,
                   double face_width);

// Figure 1's insets: the template (blue) over the scan (grey) at the start the SICP iterations
// began from and at the final pose, front and three-quarter. Pictures go to D/figures/; the
// returned figures (section "Alignment") are for AppendFigures. `frame` is the template's
// ViewFrame (rotated into the scan by each pose).
std::vector<Figure> MakeAlignFigures(const std::string& run_dir, const Mesh& template_mesh,
                                     const Mesh& scan, const AlignResult& result,
                                     const ViewFrame& template_frame, const PictureOptions& options);

// The fitted face coloured by why each vertex's final pair was kept or rejected (accepted,
// normal angle, scan boundary, template boundary, distance, trimmed), front and three-quarter,
// with a legend. Pictures go to D/figures/; section "Fit". `frame` is the scan-frame ViewFrame.
std::vector<Figure> MakeFitFigures(const std::string& run_dir, const FitResult& result,
                                   const ViewFrame& scan_frame, const PictureOptions& options);

}  // namespace facefit
