// Flags of the run report; see flags_report.h.
#include "apps/flags_report.h"

#include "facefit/util/errors.h"

DEFINE_bool(
    report, false,
    "align and fit: also write the run directory (--out_dir, else the folder of the "
    "output) with its pictures, report/index.html and report/viewer.html; track: "
    "D/report/ with the per-frame plots and the sequence's 3D view. demo always writes it.");
DEFINE_string(report_title, "facefit run", "Heading of the report page (any text).");
DEFINE_string(report_colormap, "turbo",
              "Colour map of distance and error pictures. Options are: turbo|viridis|coolwarm.");
DEFINE_double(report_distance_max, 0.0,
              "Top of the distance colour range in scan units (>= 0); 0 = three times the median "
              "distance of the aligned template to the scan.");
DEFINE_double(report_error_max, 0.0,
              "Top of the ground-truth error colour range in scan units (>= 0); 0 = the 95th "
              "percentile of the final errors.");
DEFINE_int32(report_image_width, 480, "Width of the report's main pictures in pixels (16..8192).");
DEFINE_int32(report_image_height, 560, "Height of the report's main pictures in pixels (16..8192).");
DEFINE_double(report_overlay_opacity, 1.0,
              "Opacity of the template in template-over-scan overlays, (0, 1]: 1 = one z-buffer "
              "(blue where the template is in front, grey where the scan is), below 1 = a "
              "translucent template.");
DEFINE_bool(report_viewer, true,
            "Also write report/viewer.html, the interactive 3D view of the run (scan, aligned "
            "template, fit coloured by distance, rejected vertices, rig, sequence).");
DEFINE_int32(report_viewer_triangles, 300000,
             "Display budget of the 3D view per mesh (>= 1000): larger scans are decimated for "
             "display, with a note in the page.");
DEFINE_int32(report_supersample, 2,
             "Anti-aliasing: samples per pixel along each axis (1..8; 1 = none).");

namespace facefit::app {

ReportOptions ReportOptionsFromFlags() {
  ReportOptions options;
  options.title = FLAGS_report_title;
  options.colormap = ParseColormap(FLAGS_report_colormap, "--report_colormap");
  options.distance_max = FLAGS_report_distance_max;
  options.error_max = FLAGS_report_error_max;
  options.pictures.width = FLAGS_report_image_width;
  options.pictures.height = FLAGS_report_image_height;
  options.pictures.supersample = FLAGS_report_supersample;
  options.pictures.overlay_template_opacity = FLAGS_report_overlay_opacity;
  options.viewer = FLAGS_report_viewer;
  options.viewer_options.max_triangles = FLAGS_report_viewer_triangles;
  try {
    options.Check();
  } catch (const InputError& error) {
    throw InputError(std::string("report flags: ") + error.what());
  }
  return options;
}

}  // namespace facefit::app
