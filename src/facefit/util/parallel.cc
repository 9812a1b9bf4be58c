#include "facefit/util/parallel.h"

// The OpenMP runtime's C API, declared here rather than by <omp.h>: the runtime is CHOLMOD's
// (libgomp), and clang has an <omp.h> only with LLVM's own runtime.
extern "C" {
void omp_set_dynamic(int dynamic_threads);
void omp_set_num_threads(int num_threads);
}

namespace facefit {

void OneThreadOpenMpTeams() {
  omp_set_dynamic(1);
  omp_set_num_threads(1);
}

}  // namespace facefit
