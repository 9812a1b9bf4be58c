#include "facefit/util/parallel.h"

#include <omp.h>

namespace facefit {

void OneThreadOpenMpTeams() {
  omp_set_dynamic(1);
  omp_set_num_threads(1);
}

}  // namespace facefit
