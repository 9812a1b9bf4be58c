#pragma once
// Flags of the run report (render/report.h), shared by every command that writes one: list
// "flags_report.cc" in a command's flags and call ReportOptionsFromFlags().
#include <gflags/gflags.h>

#include "facefit/render/report.h"

DECLARE_bool(report);
DECLARE_string(report_title);
DECLARE_string(report_colormap);
DECLARE_double(report_distance_max);
DECLARE_double(report_error_max);
DECLARE_int32(report_image_width);
DECLARE_int32(report_image_height);
DECLARE_int32(report_supersample);
DECLARE_double(report_overlay_opacity);
DECLARE_bool(report_viewer);
DECLARE_int32(report_viewer_triangles);

namespace facefit::app {

// ReportOptions from the report_* flags; throws InputError naming the flag for a bad value.
ReportOptions ReportOptionsFromFlags();

}  // namespace facefit::app
