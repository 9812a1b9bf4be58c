#pragma once
#include <gflags/gflags.h>

DECLARE_string(template);
DECLARE_string(scan);
DECLARE_string(out_mesh);
DECLARE_string(out_dir);
DECLARE_uint64(seed);
