#pragma once
// Flags of tracking (apps/track.h), shared by `track` and `bench-track`: list "flags_track.cc"
// (with the fit, SICP and loss flag files, "rig_unit" and "fps") and call TrackOptionsFromFlags().
#include <gflags/gflags.h>

#include "apps/track.h"

DECLARE_int32(track_iterations);
DECLARE_int32(track_rigid_iterations);
DECLARE_bool(track_reanchor);

namespace facefit::app {

// TrackOptions from the fit, SICP, tracking, --rig_unit and --fps flags; throws InputError naming
// the flag for a bad value. resume stays false.
TrackOptions TrackOptionsFromFlags();

}  // namespace facefit::app
