#include "smap/batch_ls/linear_algebra.h"

#include <dlfcn.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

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

}  // namespace
}  // namespace smap::batch_ls
