#include "smap/batch_ls/linear_algebra.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

namespace smap::batch_ls {

namespace {

// A family name from the file name of the object (Debian's layout: openblas-pthread/,
// atlas/, blas/ and lapack/ under the multiarch directory, libf77blas and liblapack_atlas
// for ATLAS' own interfaces).
std::string family_of(const std::string& path, bool lapack) {
  const std::string file = std::filesystem::path(path).filename().string();
  const auto has = [&](const char* s) { return path.find(s) != std::string::npos; };
  if (has("openblas")) return "OpenBLAS";
  if (has("atlas") || file.rfind("libf77blas", 0) == 0) return "ATLAS";
  if (has("mkl")) return "MKL";
  if (has("blis")) return "BLIS";
  if (has("/blas/") || has("/lapack/") || file.rfind("libblas", 0) == 0 ||
      file.rfind("liblapack", 0) == 0) {
    return lapack ? "reference LAPACK" : "reference BLAS";
  }
  return file;
}

/// The address of `name` in the object `info` describes, so that another loaded OpenBLAS
/// does not answer: a shared BLAS is asked through its own handle (itself and what it
/// loads: Debian's OpenBLAS libblas.so.3 calls into libopenblas.so.0), a BLAS linked into
/// the program must define it there. Null if neither.
void* symbol_of(const Dl_info& info, bool in_program, const char* name) {
  void* handle =
      in_program ? dlopen(nullptr, RTLD_LAZY) : dlopen(info.dli_fname, RTLD_LAZY | RTLD_NOLOAD);
  if (handle == nullptr) return nullptr;
  void* address = dlsym(handle, name);
  dlclose(handle);
  Dl_info found{};
  if (address != nullptr && in_program &&
      (dladdr(address, &found) == 0 || found.dli_fbase != info.dli_fbase)) {
    return nullptr;
  }
  return address;
}

/// Whether the object `info` describes is the one that holds this code, i.e. the BLAS is
/// linked into the program (cmake/StaticCli.cmake) rather than a shared object.
bool in_this_program(const Dl_info& info) {
  Dl_info self{};
  return dladdr(reinterpret_cast<void*>(&in_this_program), &self) != 0 &&
         self.dli_fbase == info.dli_fbase;
}

LinearAlgebraLibrary find(const char* symbol, bool lapack) {
  LinearAlgebraLibrary library;
  library.symbol = symbol;
  void* address = dlsym(RTLD_DEFAULT, symbol);
  Dl_info info{};
  if (address == nullptr || dladdr(address, &info) == 0 || info.dli_fname == nullptr) {
    library.name = "none loaded";
    return library;
  }
  library.linked_in = in_this_program(info);
  std::error_code error;
  const std::filesystem::path canonical =
      std::filesystem::canonical(library.linked_in ? "/proc/self/exe" : info.dli_fname, error);
  library.path = error ? std::string(info.dli_fname) : canonical.string();
  using Config = char* (*)();
  const auto config =
      reinterpret_cast<Config>(symbol_of(info, library.linked_in, "openblas_get_config"));
  library.name = config != nullptr ? "OpenBLAS" : family_of(library.path, lapack);
  if (config != nullptr) {
    // openblas_get_config() is OpenBLAS' own (version, build options, the core it runs on).
    library.detail = config();
    using Threads = int (*)();
    if (const auto threads = reinterpret_cast<Threads>(
            symbol_of(info, library.linked_in, "openblas_get_num_threads"))) {
      const int n = threads();
      library.detail += "; " + std::to_string(n) + (n == 1 ? " thread" : " threads");
    }
  }
  return library;
}

std::string describe(const LinearAlgebraLibrary& library) {
  std::string text = library.name;
  if (!library.detail.empty()) text += " (" + library.detail + ")";
  if (!library.path.empty()) text += (library.linked_in ? " linked into " : " ") + library.path;
  return text;
}

}  // namespace

LinearAlgebraLibraries linear_algebra_libraries() {
  LinearAlgebraLibraries libraries{find("dgemm_", false), find("dpotrf_", true)};
  using Levels = int (*)();
  if (const auto levels =
          reinterpret_cast<Levels>(dlsym(RTLD_DEFAULT, "omp_get_max_active_levels"))) {
    libraries.openmp_max_active_levels = levels();
  }
  return libraries;
}

bool serialize_openmp() {
  using SetLevels = void (*)(int);
  const auto set = reinterpret_cast<SetLevels>(dlsym(RTLD_DEFAULT, "omp_set_max_active_levels"));
  if (set != nullptr) set(0);
  return set != nullptr;
}

bool use_default_openmp_threads() {
  for (const char* variable :
       {"OMP_NUM_THREADS", "OMP_THREAD_LIMIT", "OMP_MAX_ACTIVE_LEVELS", "OMP_NESTED"}) {
    if (std::getenv(variable) != nullptr) return false;
  }
  return serialize_openmp();
}

bool set_blas_threads(int threads) {
  void* address = dlsym(RTLD_DEFAULT, "dgemm_");
  Dl_info info{};
  if (threads < 1 || address == nullptr || dladdr(address, &info) == 0 ||
      info.dli_fname == nullptr) {
    return false;
  }
  using SetThreads = void (*)(int);
  const auto set = reinterpret_cast<SetThreads>(
      symbol_of(info, in_this_program(info), "openblas_set_num_threads"));
  if (set != nullptr) set(threads);
  return set != nullptr;
}

bool use_default_blas_threads() {
  if (std::getenv("OPENBLAS_NUM_THREADS") != nullptr || std::getenv("OMP_NUM_THREADS") != nullptr) {
    return false;
  }
  return set_blas_threads(1);
}

std::string describe(const LinearAlgebraLibraries& libraries) {
  std::string text = "BLAS " + describe(libraries.blas) + "; LAPACK " + describe(libraries.lapack);
  const int levels = libraries.openmp_max_active_levels;
  if (levels == 0) text += "; OpenMP regions serial";
  if (levels > 0) {
    text += "; OpenMP regions parallel (max-active-levels " + std::to_string(levels) + ")";
  }
  return text;
}

}  // namespace smap::batch_ls
