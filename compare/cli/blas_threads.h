// OpenBLAS' thread count in a `smap` that links it statically (cmake/StaticCli.cmake).
// OpenBLAS starts its worker threads in its own constructor, before main(), from
// OPENBLAS_NUM_THREADS or OMP_NUM_THREADS, else one per core; a worker left idle spins on
// sched_yield for a tenth of a second after each call, against Ceres' threads on the same
// cores (perf on smallGrid3D: a fifth of the process' samples). set_blas_threads() after
// the fact lowers the count but leaves the worker spinning, so the CLI sets the variable
// before OpenBLAS reads it, in a constructor of higher priority. Shared-library builds
// keep batch_ls::use_default_blas_threads() alone: a library's constructor runs before any
// of the executable's.
#pragma once

namespace smap::cli {

/// Removes OPENBLAS_NUM_THREADS again if the early constructor set it (so that the
/// programs `smap` starts, the plotting Python, see the user's environment); false if the
/// user had set it or OMP_NUM_THREADS, or the BLAS is a shared library.
bool restore_blas_environment();

}  // namespace smap::cli
