#pragma once
// A static HTML report of one run: pictures (the paper's Figures 1, 2, 3 and 5 for this run),
// metrics tables from the run's JSON files, the flags used. No network, no scripts, no external
// style sheets: D/report/index.html plus PNG/SVG files beside it, linked relatively, so the folder
// can be copied or mailed as is.
//
// Run directory convention. D is the --out_dir of `facefit align`, `facefit fit`, `facefit demo`;
// every file is optional and the report shows what it finds:
//   D/flags.txt           the command's flags, one "--name=value" per line (gflags flagfile form).
//   D/align.json          the alignment: the transform scan_from_template in the layout of
//                         io/transform_json.h ("scale", "rotation" 3x3 row-major, "translation"),
//                         at the top level or under "scan_from_template"; "rms_history" (RMS of
//                         the accepted pairs per iteration, scan units), "iterations",
//                         "converged", "seconds", any other scalars; optionally
//                         "transform_history" (one transform per iteration) for inset overlays.
//   D/fit.json            the fit: "stages": [{"ks", "kb", "kc", "rms" (scan units),
//                         "accepted_fraction", "energy", "seconds", ...}], "seconds", any other
//                         scalars (pipeline/figures.h FitResultToJson; `facefit fit
//                         --out_metrics=D/fit.json` writes it, with the alignment under
//                         "alignment", used when align.json is absent).
//   D/truth.json          synthetic runs: the true scan_from_template (same layout) and
//                         optionally "face_width" (scan units) and "unit" (e.g. "mm", used to
//                         label lengths). When absent, D/ground_truth.json of a synth-scan case
//                         folder (synth/synth_case.h) is read instead, so a case folder can be
//                         a run directory.
//   D/template.EXT        the template, template frame (EXT: obj, ply, wrl, abs, abs.gz).
//   D/scan.EXT            the scan, scan frame. When absent, --scan in flags.txt is used (a path
//                         absolute or relative to the current directory), else fit.json's
//                         "scan"; likewise --template and "template".
//   D/aligned.EXT         the template moved by the alignment (scan frame).
//   D/fitted.EXT          the fitted template (scan frame, template topology).
//   D/ground_truth.EXT    the true face in template topology (scan frame), when known.
//   D/ground_truth_visible.txt  per template vertex, 1 when the scan measured it, else 0.
//   D/template_landmarks.csv, D/scan_landmarks.csv  matching landmark positions ("x,y,z" lines
//                         or .bnd; template frame and scan frame): the report maps each template
//                         landmark through its closest template triangle onto the aligned and
//                         fitted meshes and measures the distance to the scan's landmark. When
//                         absent, --template_landmarks / --scan_landmarks in flags.txt are used.
//   D/stages/*.EXT        the fitted template after each annealing stage, in file-name order
//                         (stage_00.obj, stage_01.obj, ...), matching fit.json's "stages".
//   D/pair_status.txt     per template vertex, the status of its final pair (pairs.h
//                         PairStatusName: accepted, normal_angle, ...); the 3D view marks the
//                         rejected ones.
//   D/texture/colors.ply  the fit coloured by texture reconstruction (pipeline/texture.h); when
//                         absent, colors.ply in --texture_dir of flags.txt.
//   D/rig.glb             a personal rig (io/gltf.h), else the .glb --out of flags.txt names
//                         (`facefit rig --report`): the 3D view has a slider per expression.
//   D/figures.json        figures made elsewhere (pipeline/figures.h, later texture, expression
//                         and tracking steps): {"figures": [Figure, ...]} (FigureToJson).
// The report writes D/report/index.html, D/report/*.png, *.svg, D/report/metrics.json (the
// computed headline numbers) and D/report/viewer.html, the interactive 3D view (render/viewer.h)
// of the scan, the aligned template, the fit coloured by its distance to the scan with its
// rejected vertices, the textured fit and the rig.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "facefit/render/colormap.h"
#include "facefit/render/mesh_pictures.h"
#include "facefit/render/rasterizer.h"
#include "facefit/render/run_metrics.h"
#include "facefit/render/viewer.h"

namespace facefit {

// One figure of the report: a row of pictures with a title and a caption.
struct Figure {
  // Report section, e.g. "Inputs", "Alignment", "Fit", "Accuracy", "Texture", "Expressions",
  // "Tracking". Known sections appear in that order, others after them in order of appearance.
  std::string section;
  std::string title;
  // Paths relative to the run directory ("report/scan_front.png", "figures/smile.png").
  std::vector<std::string> images;
  std::string caption;
};

nlohmann::json FigureToJson(const Figure& figure);
// Throws InputError naming `where` for a missing title or images that are not strings.
Figure FigureFromJson(const nlohmann::json& json, const std::string& where);
// Adds `figures` to D/figures.json (created when missing), atomically.
void AppendFigures(const std::string& run_dir, const std::vector<Figure>& figures);
// Replaces D/figures.json with `figures` (a command starting a run afresh), atomically.
void WriteFigures(const std::string& run_dir, const std::vector<Figure>& figures);

struct ReportOptions {
  // Heading of the page. Default "facefit run".
  std::string title = "facefit run";
  // Size and look of the main pictures. Default 480 by 560 (faces are taller than wide).
  PictureOptions pictures = [] {
    PictureOptions p;
    p.width = 480;
    p.height = 560;
    return p;
  }();
  // Size of each per-stage distance map (Figure 2), 16..8192 pixels. Defaults 300 by 350.
  int stage_width = 300;
  int stage_height = 350;
  // At most this many stage pictures (first and last always kept, others evenly spaced), >= 2.
  // Default 10.
  int max_stage_pictures = 10;
  // Colour map of distances and errors. Default turbo (the paper's rainbow look).
  Colormap colormap = Colormap::kTurbo;
  // Top of the distance colour range, scan units; 0 picks three times the median distance of the
  // aligned template to the scan (at most its 95th percentile), so the fit's progress shows
  // against its starting point. >= 0. Default 0.
  double distance_max = 0.0;
  // Top of the ground-truth error colour range, scan units; 0 picks the 95th percentile of the
  // final errors. >= 0. Default 0.
  double error_max = 0.0;
  // Up and forward directions of the template (template frame); scan-frame views rotate them by
  // the alignment. Default +y up, +z forward.
  ViewFrame template_frame;
  // Checkerboard squares across the UV square (Figure 3), 2..256. Default 16.
  int checker_squares = 16;
  // Unit of the scan's lengths for labels ("mm", "cm", ...); empty takes truth's "unit" when
  // there is one, else "scan units". Default empty.
  std::string unit;
  // Figures to show besides those of D/figures.json (images relative to the run directory).
  std::vector<Figure> extra_figures;
  // Write D/report/viewer.html (when this facefit carries the viewer). Default true.
  bool viewer = true;
  // Its display budgets.
  ViewerOptions viewer_options;

  void Check() const;
};

// What the report found and computed. Numbers are in scan units unless stated.
struct RunSummary {
  std::string report_path;  // D/report/index.html.
  std::string viewer_path;  // D/report/viewer.html, or empty when none was written.
  // Alignment against truth.json (both align.json and truth.json present).
  bool has_alignment_error = false;
  SimilarityError alignment_error;
  // Unit of lengths: truth's "unit" when known, else "scan units".
  std::string unit = "scan units";
  // Fitted vertices against ground_truth (same topology): all of them, and those the scan
  // measured (D/ground_truth_visible.txt: one 0/1 per template vertex, per line).
  bool has_vertex_error = false;
  ErrorSummary vertex_error;
  bool has_visible_vertex_error = false;
  ErrorSummary visible_vertex_error;
  // Landmarks (template_landmarks / scan_landmarks): carried by the fitted template, and by the
  // aligned template (rigid only), against the scan's landmarks.
  bool has_landmark_error = false;
  ErrorSummary landmark_error;
  ErrorSummary rigid_landmark_error;
  // Fitted vertices to the scan surface (closest points, every vertex).
  bool has_scan_distance = false;
  ErrorSummary fitted_to_scan;
  // Width of the face the percentages refer to (truth.json "face_width", else measured on the
  // ground truth, else on the aligned or fitted template); 0 when unknown.
  double face_width = 0.0;
  // "seconds" of align.json and fit.json; negative when absent.
  double align_seconds = -1.0;
  double fit_seconds = -1.0;
  std::vector<Figure> figures;  // Every figure shown, in page order.
};

// Reads D (see the convention above), renders the pictures, writes D/report/. Throws InputError
// when D is not a directory or one of its files is malformed.
RunSummary WriteRunReport(const std::string& run_dir, const ReportOptions& options);

// The metrics JSON written as D/report/metrics.json.
nlohmann::json RunSummaryToJson(const RunSummary& summary);

// A few lines for the terminal: where the report is and the headline numbers it found.
std::string FormatRunSummary(const RunSummary& summary);

}  // namespace facefit
