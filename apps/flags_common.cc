// Flags shared by several commands. A command lists the ones it takes in its Command::flags.
#include <gflags/gflags.h>

DEFINE_string(template, "", "Template mesh (.obj, .ply): a clean open face; its vertex order is kept.");
DEFINE_string(scan, "", "Range scan (.obj, .ply, .abs, .abs.gz, .wrl), any unit.");
DEFINE_string(out_mesh, "", "Output mesh path (.obj or .ply); written atomically.");
DEFINE_string(out_dir, "", "Output directory; created when missing.");
DEFINE_uint64(seed, 1, "Random seed (any non-negative integer); the same seed gives the same bytes.");
