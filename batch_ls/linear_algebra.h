// Which BLAS and LAPACK this process runs on. CHOLMOD's supernodal factorisation (every
// batch iteration's linear solve, the marginal covariances) spends its time in BLAS level 3
// (dgemm_, dsyrk_) and LAPACK's dpotrf_, so the library the dynamic linker bound them to
// sets the speed of a solve (bench/RESULTS.md "The BLAS"): Debian's libceres-dev pulls in
// ATLAS, and the libblas.so.3 / liblapack.so.3 alternatives may point to OpenBLAS, ATLAS or
// the reference implementation.
#pragma once

#include <string>

namespace smap::batch_ls {

struct LinearAlgebraLibrary {
  std::string symbol;      ///< the symbol looked up, e.g. "dgemm_"
  std::string path;        ///< the shared object defining it (symlinks resolved); empty if none
  std::string name;        ///< "OpenBLAS", "ATLAS", "reference BLAS", "reference LAPACK", …
  std::string detail;      ///< OpenBLAS' openblas_get_config() (version, core) and threads
  bool linked_in = false;  ///< linked into the program (cmake/StaticCli.cmake), not shared
};

struct LinearAlgebraLibraries {
  LinearAlgebraLibrary blas;    ///< the object behind dgemm_
  LinearAlgebraLibrary lapack;  ///< the object behind dpotrf_
  /// The OpenMP runtime's max-active-levels (omp_get_max_active_levels), -1 when the
  /// process has no OpenMP runtime; 0: every parallel region runs on the thread that
  /// reaches it (serialize_openmp).
  int openmp_max_active_levels = -1;
};

/// The libraries the process resolves dgemm_ and dpotrf_ to, as the dynamic linker does for
/// CHOLMOD: dlsym(RTLD_DEFAULT) (the global lookup order, e.g. ATLAS' libf77blas before the
/// libblas.so.3 alternative when both are loaded), then dladdr() for the defining object.
LinearAlgebraLibraries linear_algebra_libraries();

/// Sets the threads of the BLAS that dgemm_ binds to, where it is OpenBLAS
/// (openblas_set_num_threads, looked up in that very object); false for a BLAS without that
/// control (ATLAS, the reference BLAS). CHOLMOD's supernodes on pose graphs are small: one
/// thread beat OpenBLAS' default of one per core on every graph measured (bench/RESULTS.md
/// "The BLAS"), and idle OpenBLAS threads spin against Ceres' own.
bool set_blas_threads(int threads);

/// The BLAS threads a process uses unless the user says otherwise: set_blas_threads(1) when
/// neither OPENBLAS_NUM_THREADS nor OMP_NUM_THREADS is set (the CLI and the Python module
/// call it at start). Returns whether it set them.
bool use_default_blas_threads();

/// Makes every OpenMP parallel region of the process run on the thread that reaches it:
/// omp_set_max_active_levels(0), looked up in whatever OpenMP runtime the process has (the
/// libgomp linked into `smap`, or the shared one libcholmod loads). CHOLMOD's supernodal
/// factorisation (Debian's SuiteSparse 5.12, every 3-D and most larger 2-D batch
/// iterations) runs loops of each supernode of more than 128 rows in OpenMP regions with a
/// num_threads clause fixed when it was built, a team of four threads here (three created,
/// traced in gdb), which neither OMP_NUM_THREADS nor Ceres' num_threads limits. On two
/// cores the team's barriers and futex waits cost more than its threads compute: serial
/// regions solved smallGrid3D, sphere2500 and parking-garage in about half the wall time
/// (bench/RESULTS.md "CHOLMOD's OpenMP team"). False if the process has no OpenMP runtime.
bool serialize_openmp();

/// What a process does unless the user configured OpenMP: serialize_openmp() when none of
/// OMP_NUM_THREADS, OMP_THREAD_LIMIT, OMP_MAX_ACTIVE_LEVELS or OMP_NESTED is set (the CLI
/// and the benchmarks call it at start; the Python module leaves its host's OpenMP alone).
/// Returns whether it serialized.
bool use_default_openmp_threads();

/// One line for a summary: "BLAS OpenBLAS 0.3.21 … (/usr/lib/…/libopenblasp-r0.3.21.so);
/// LAPACK … (…)", then "; OpenMP regions serial" or "; OpenMP regions parallel (max-active-levels
/// N)" where the process has an OpenMP runtime.
std::string describe(const LinearAlgebraLibraries& libraries);

}  // namespace smap::batch_ls
