#include "smap/compare/cli/blas_threads.h"

#include <cstdlib>

namespace smap::cli {

namespace {

bool preset = false;  // set before main(), read after: no other thread exists yet

#if SMAP_STATIC_BLAS
// Priority 101 runs before every constructor without one, OpenBLAS' gotoblas_init among
// them (the linker sorts .init_array.00101 ahead of .init_array).
__attribute__((constructor(101))) void one_blas_thread_unless_told() {
  if (std::getenv("OPENBLAS_NUM_THREADS") != nullptr || std::getenv("OMP_NUM_THREADS") != nullptr) {
    return;
  }
  preset = ::setenv("OPENBLAS_NUM_THREADS", "1", 0) == 0;
}
#endif

}  // namespace

bool restore_blas_environment() {
  if (!preset) return false;
  preset = false;
  return ::unsetenv("OPENBLAS_NUM_THREADS") == 0;
}

}  // namespace smap::cli
