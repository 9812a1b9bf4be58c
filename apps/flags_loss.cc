// The robust-loss flags; see flags_loss.h. Defaults equal SicpOptions' defaults (align.h).
#include "apps/flags_loss.h"

#include "solvers/ceres/loss_registry.h"

// The help lists every name of the loss table, built at compile time (loss_registry.h).
DEFINE_string(loss, "huber", ::facefit::kLossFlagHelp.data());
DEFINE_double(loss_scale, 0.05,
              "Where --loss bends, as a fraction (> 0) of the template size h = scale x RMS "
              "distance of the template's vertices from their centroid, i.e. the template's size "
              "in scan units (0.05 is 3 mm on a 60 mm-RMS-radius face, in any unit).");
