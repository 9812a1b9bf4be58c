// Flags of the SICP alignment; see flags_sicp.h. Every default equals SicpOptions' default.
#include "apps/flags_sicp.h"

#include <cmath>
#include <sstream>
#include <string>

#include "apps/flags_common.h"
#include "apps/flags_fit.h"
#include "apps/flags_loss.h"
#include "facefit/util/errors.h"

DEFINE_string(init, "global",
              "How the first pose is found. Options are: centroid|global (centroid: the paper's "
              "eq. 3, centroids and mean spreads matched, R = I; global: thousands of scored "
              "starting poses over rotations, scales and positions, the best refined).");
DEFINE_double(init_max_rotation_deg, 30.0,
              "--init=global: largest rotation (degrees, [0, 180]) between the template's and "
              "the scan's frames that the starting rotations cover; a range scan facing further "
              "away (a camera's frame) is searched about its facing at any roll.");
DEFINE_bool(estimate_scale, true,
            "Estimate the scale. --noestimate_scale: rigid ICP with the scale fixed at 1 (the "
            "template's units taken to be the scan's), the paper's plain-ICP baseline.");
DEFINE_string(residual, "point_to_plane",
              "Residual of every SICP pair. Options are: point_to_point|point_to_plane.");
DEFINE_int32(max_iterations, 50, "Most SICP iterations of the final stage (>= 1).");
DEFINE_double(tolerance, 1e-4,
              "Stop when |rms_k - rms_j| / rms_j < tolerance for j = k-1 or k-2, rms_k being the "
              "RMS distance of the accepted pairs at iteration k (k-2 ends the two-state cycles "
              "of a pair switching in and out; >= 0; 0 runs --max_iterations).");
DEFINE_string(scale_bounds, "0.5,2",
              "ICPBS scale bounds 'lo,hi' relative to the starting scale: the scale stays within "
              "[lo, hi] x start (0 < lo <= 1 <= hi; 'hi' may be inf).");
DEFINE_double(trim_fraction, 0.0,
              "Reject this fraction [0, 1) of the accepted pairs, farthest first, every iteration.");
DEFINE_double(reject_normal_angle_deg, 60.0,
              "Reject pairs whose normals differ by more than this (degrees, (0, 180]; 180 "
              "disables).");
DEFINE_bool(reject_boundary, true,
            "Reject pairs whose closest point lies on the scan's boundary (holes, outline).");
DEFINE_double(reject_distance, 0.1,
              "Reject pairs farther than this fraction of the template size h (scale x RMS radius "
              "of the template; >= 0, 0 disables).");
DEFINE_bool(symmetric, true,
            "Also pair scan points near the template with their closest template point.");
DEFINE_bool(mirror, true,
            "Keep the face's bilateral symmetry: after SICP, fit the scan's mirror plane around "
            "the aligned template, turn the template's plane onto it and go on with steps that "
            "keep it (true|false; needs --symmetric, closed_form, point_to_plane).");
DEFINE_bool(stretch, true,
            "After SICP (and --mirror), fit a scale per template axis (width, height, depth) and "
            "take that stretched pose's nearest similarity: another person's face is not a scaled "
            "template (true|false; needs closed_form, point_to_plane and scale estimation).");
DEFINE_double(stretch_max_ratio, 1.5,
              "--stretch: the largest axis scale is at most this times the smallest ([1, 4]).");
DEFINE_int32(stretch_sample, 3000,
             "--stretch: template vertices per iteration of the stretch step, drawn once with "
             "--seed; 0 = all (>= 0).");
DEFINE_int32(sample, 1000,
             "Template vertices per SICP iteration (and scan points for --symmetric), drawn once "
             "with --seed; 0 = all (>= 0).");

namespace facefit::app {
namespace {

// "lo,hi" with lo, hi numbers ("inf" allowed for hi).
void ParseScaleBounds(const std::string& text, double* lo, double* hi) {
  std::istringstream in(text);
  std::string lo_text, hi_text;
  if (!std::getline(in, lo_text, ',') || !std::getline(in, hi_text) || lo_text.empty() ||
      hi_text.empty()) {
    ThrowExpected("--scale_bounds", "'lo,hi' (e.g. 0.5,2)", "'" + text + "'");
  }
  try {
    size_t used_lo = 0, used_hi = 0;
    *lo = std::stod(lo_text, &used_lo);
    *hi = std::stod(hi_text, &used_hi);
    if (used_lo != lo_text.size() || used_hi != hi_text.size()) throw std::invalid_argument("");
  } catch (const std::exception&) {
    ThrowExpected("--scale_bounds", "two numbers 'lo,hi' (e.g. 0.5,2)", "'" + text + "'");
  }
  if (!(*lo > 0.0 && *lo <= 1.0 && *hi >= 1.0) || std::isnan(*hi)) {
    ThrowExpected("--scale_bounds", "0 < lo <= 1 <= hi", "'" + text + "'");
  }
}

std::string FlagName(const std::string& field) {
  // SicpOptions::Check() names fields; the flags are named after them.
  if (field == "min_scale_ratio,max_scale_ratio") return "--scale_bounds";
  return "--" + field;
}

}  // namespace

SicpOptions SicpOptionsFromFlags() {
  SicpOptions options;
  options.init = ParseSicpInit(FLAGS_init, "--init");
  options.init_max_rotation_deg = FLAGS_init_max_rotation_deg;
  options.estimate_scale = FLAGS_estimate_scale;
  options.solver = ParseSicpSolver(FLAGS_solver, "--solver");
  options.residual = ParseSicpResidual(FLAGS_residual, "--residual");
  options.loss = FLAGS_loss;
  options.loss_scale = FLAGS_loss_scale;
  options.max_iterations = FLAGS_max_iterations;
  options.tolerance = FLAGS_tolerance;
  ParseScaleBounds(FLAGS_scale_bounds, &options.min_scale_ratio, &options.max_scale_ratio);
  options.trim_fraction = FLAGS_trim_fraction;
  options.reject_normal_angle_deg = FLAGS_reject_normal_angle_deg;
  options.reject_boundary = FLAGS_reject_boundary;
  options.reject_distance = FLAGS_reject_distance;
  options.symmetric = FLAGS_symmetric;
  options.mirror = FLAGS_mirror;
  options.stretch = FLAGS_stretch;
  options.stretch_max_ratio = FLAGS_stretch_max_ratio;
  options.stretch_sample = FLAGS_stretch_sample;
  options.sample = FLAGS_sample;
  options.seed = FLAGS_seed;
  try {
    options.Check();
  } catch (const InputError& error) {
    // "SicpOptions.field: ..." -> "--flag: ...", so the message names what the user typed.
    std::string message = error.what();
    const std::string prefix = "SicpOptions.";
    if (message.rfind(prefix, 0) == 0) {
      const size_t colon = message.find(':');
      message = FlagName(message.substr(prefix.size(), colon - prefix.size())) +
                message.substr(colon);
    }
    throw InputError(message);
  }
  return options;
}

}  // namespace facefit::app
