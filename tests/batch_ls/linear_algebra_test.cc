#include "smap/batch_ls/linear_algebra.h"

#include <dlfcn.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "smap/batch_ls/solve.h"
#include "test_graphs.h"

namespace smap::batch_ls {
namespace {

// dgemm_ is what CHOLMOD's supernodal factorisation spends its time in. Debian's libceres
// names ATLAS' libf77blas.so.3, which would answer first; the build names libblas.so.3 ahead
// of every library (top-level CMakeLists, SMAP_BLAS_FIRST), so the alternative answers.
TEST(LinearAlgebra, DgemmBindsToTheLibblasAlternativeTheBuildNamesFirst) {
#ifndef SMAP_LINKED_BLAS
  GTEST_SKIP() << "built with SMAP_BLAS_FIRST=OFF or without libblas.so.3";
#else
  const LinearAlgebraLibraries libraries = linear_algebra_libraries();
  const std::string alternative = std::filesystem::canonical(SMAP_LINKED_BLAS).string();
  EXPECT_EQ(libraries.blas.path, alternative) << describe(libraries);
  EXPECT_NE(libraries.blas.name, "none loaded");
#endif
}

TEST(LinearAlgebra, LapackIsFoundAndDescribed) {
  const LinearAlgebraLibraries libraries = linear_algebra_libraries();
  EXPECT_EQ(libraries.lapack.symbol, "dpotrf_");
  EXPECT_FALSE(libraries.lapack.path.empty()) << describe(libraries);
  const std::string text = describe(libraries);
  EXPECT_EQ(text.rfind("BLAS ", 0), 0u) << text;
  EXPECT_NE(text.find("; LAPACK "), std::string::npos) << text;
}

TEST(LinearAlgebra, OpenBlasThreadsAreSetInTheObjectDgemmBindsTo) {
  const LinearAlgebraLibraries libraries = linear_algebra_libraries();
  const bool openblas = libraries.blas.name == "OpenBLAS";
  EXPECT_EQ(set_blas_threads(1), openblas) << describe(libraries);
  EXPECT_FALSE(set_blas_threads(0));
  if (!openblas) GTEST_SKIP() << "the BLAS is " << libraries.blas.name << ": no thread control";
  void* handle = dlopen(libraries.blas.path.c_str(), RTLD_LAZY | RTLD_NOLOAD);
  ASSERT_NE(handle, nullptr) << libraries.blas.path;
  using GetThreads = int (*)();
  const auto get = reinterpret_cast<GetThreads>(dlsym(handle, "openblas_get_num_threads"));
  ASSERT_NE(get, nullptr);
  EXPECT_EQ(get(), 1);
  dlclose(handle);
  const std::string detail = linear_algebra_libraries().blas.detail;
  EXPECT_NE(detail.find("; 1 thread"), std::string::npos) << detail;
  EXPECT_FALSE(libraries.blas.linked_in);  // the tests link the shared libraries
}

// The threads of this process.
int threads_now() {
  int n = 0;
  for ([[maybe_unused]] const auto& task : std::filesystem::directory_iterator("/proc/self/task")) {
    ++n;
  }
  return n;
}

// Run in a fresh process: a few batch iterations on a 3-D graph whose factor has
// supernodes of more than 128 rows, where CHOLMOD opens its OpenMP regions; exits with the
// number of threads the solve added.
[[noreturn]] void solve_and_exit_with_the_threads_it_added(bool serial) {
  if (serial) EXPECT_TRUE(serialize_openmp());
  testing::Simulation s;
  s.poses = 300;
  s.loops = 300;
  const testing::SimulatedGraph sim = testing::simulate3d(s);
  const int before = threads_now();
  BatchOptions options;
  options.max_iterations = 2;
  solve(sim.graph, options);
  std::exit(threads_now() - before);
}

TEST(LinearAlgebra, SerializedOpenMpTheSupernodalFactorisationStartsNoThreads) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");  // a fresh process, no OpenMP pool yet
  EXPECT_EXIT(solve_and_exit_with_the_threads_it_added(true), ::testing::ExitedWithCode(0), "");
  // The control: with the runtime's defaults CHOLMOD's team adds threads (three here).
  EXPECT_EXIT(
      solve_and_exit_with_the_threads_it_added(false),
      [](int status) { return WIFEXITED(status) && WEXITSTATUS(status) > 0; }, "");
}

TEST(LinearAlgebra, TheSummarySaysWhetherOpenMpRegionsAreSerial) {
  using Levels = int (*)();
  using SetLevels = void (*)(int);
  const auto get = reinterpret_cast<Levels>(dlsym(RTLD_DEFAULT, "omp_get_max_active_levels"));
  const auto set = reinterpret_cast<SetLevels>(dlsym(RTLD_DEFAULT, "omp_set_max_active_levels"));
  ASSERT_NE(get, nullptr) << "no OpenMP runtime (libcholmod loads libgomp)";
  ASSERT_NE(set, nullptr);
  const int before = get();
  ASSERT_TRUE(serialize_openmp());
  EXPECT_EQ(get(), 0);
  EXPECT_EQ(linear_algebra_libraries().openmp_max_active_levels, 0);
  std::string text = describe(linear_algebra_libraries());
  EXPECT_NE(text.find("; OpenMP regions serial"), std::string::npos) << text;
  set(1);
  text = describe(linear_algebra_libraries());
  EXPECT_NE(text.find("; OpenMP regions parallel (max-active-levels 1)"), std::string::npos)
      << text;
  set(before);
}

TEST(LinearAlgebra, TheUsersOpenMpSettingsAreLeftAlone) {
  using Levels = int (*)();
  const auto get = reinterpret_cast<Levels>(dlsym(RTLD_DEFAULT, "omp_get_max_active_levels"));
  ASSERT_NE(get, nullptr);
  const int before = get();
  for (const char* variable :
       {"OMP_NUM_THREADS", "OMP_THREAD_LIMIT", "OMP_MAX_ACTIVE_LEVELS", "OMP_NESTED"}) {
    ASSERT_EQ(std::getenv(variable), nullptr) << variable << " is set for the test";
    setenv(variable, "2", 1);
    EXPECT_FALSE(use_default_openmp_threads()) << variable;
    EXPECT_EQ(get(), before) << variable;
    unsetenv(variable);
  }
}

}  // namespace
}  // namespace smap::batch_ls
