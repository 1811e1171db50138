// `smap --version` names the BLAS a run binds to and the threads it runs: one unless the
// user sets OPENBLAS_NUM_THREADS or OMP_NUM_THREADS (batch_ls/linear_algebra.h), also when
// OpenBLAS is linked in and starts its threads before main() (compare/cli/blas_threads.h).
#include <gtest/gtest.h>

#include <string>

#include "smap/tests/compare/cli_support.h"

namespace smap::cli {
namespace {

using SmapVersion = testing::SmapCliTest;
using testing::Outcome;

constexpr const char* kNoThreadVariables = "-u OPENBLAS_NUM_THREADS -u OMP_NUM_THREADS";

/// The "BLAS …;" part of the version's last line.
std::string blas_of(const Outcome& r) {
  const std::size_t at = r.out.find("\nBLAS ");
  if (at == std::string::npos) return "";
  return r.out.substr(at + 1, r.out.find("; LAPACK ", at) - at - 1);
}

TEST_F(SmapVersion, NamesTheBlasItBindsTo) {
  const Outcome r = run("--version", kNoThreadVariables);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("smap ", 0), 0u) << r.out;
  EXPECT_NE(r.out.find("\nCeres 2."), std::string::npos) << r.out;
  const std::string blas = blas_of(r);
  EXPECT_FALSE(blas.empty()) << r.out;
  EXPECT_EQ(blas.find("none loaded"), std::string::npos) << r.out;
#if SMAP_CLI_STATIC_BLAS
  // cmake/StaticCli.cmake: OpenBLAS is inside the executable, and says so.
  EXPECT_EQ(blas.rfind("BLAS OpenBLAS (", 0), 0u) << blas;
  EXPECT_NE(blas.find(" linked into /"), std::string::npos) << blas;
  EXPECT_NE(r.out.find("LAPACK OpenBLAS ("), std::string::npos) << r.out;
#endif
}

TEST_F(SmapVersion, OpenBlasRunsOneThreadUnlessTheUserSetsOne) {
  const std::string blas = blas_of(run("--version", kNoThreadVariables));
  if (blas.rfind("BLAS OpenBLAS (", 0) != 0) GTEST_SKIP() << blas << ": no thread control";
  EXPECT_NE(blas.find("; 1 thread)"), std::string::npos) << blas;
  const std::string two = blas_of(run("--version", "-u OMP_NUM_THREADS OPENBLAS_NUM_THREADS=2"));
  EXPECT_NE(two.find("; 2 threads)"), std::string::npos) << two;
  const std::string omp = blas_of(run("--version", "-u OPENBLAS_NUM_THREADS OMP_NUM_THREADS=2"));
  EXPECT_NE(omp.find("; 2 threads)"), std::string::npos) << omp;
}

// CHOLMOD's OpenMP team (batch_ls/linear_algebra.h): serial regions unless the user set
// one of the OpenMP variables.
TEST_F(SmapVersion, OpenMpRegionsAreSerialUnlessTheUserConfiguresOpenMp) {
  constexpr const char* kNoOpenMpVariables =
      "-u OMP_NUM_THREADS -u OMP_THREAD_LIMIT -u OMP_MAX_ACTIVE_LEVELS -u OMP_NESTED";
  const Outcome r = run("--version", kNoOpenMpVariables);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("; OpenMP regions serial\n"), std::string::npos) << r.out;
  const Outcome mine = run("--version", std::string(kNoOpenMpVariables) + " OMP_THREAD_LIMIT=2");
  ASSERT_EQ(mine.exit_code, 0) << mine.err;
  EXPECT_NE(mine.out.find("; OpenMP regions parallel (max-active-levels "), std::string::npos)
      << mine.out;
}

#if SMAP_CLI_STATIC_BLAS
// cmake/StaticCli.cmake: the command loads no shared object for what it links in (OpenBLAS,
// glog's libunwind and its liblzma, OpenMP, libstdc++), and has a fixed address.
TEST_F(SmapVersion, TheStaticCommandLoadsOnlyLibcLibmAndMetis) {
  const std::string listing = dir_ / "dynamic.txt";
  const std::string command =
      std::string("readelf -d -h '") + SMAP_EXECUTABLE + "' >'" + listing + "' 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  const std::string text = slurp(listing);
  EXPECT_NE(text.find("Type:                              EXEC"), std::string::npos)
      << "not linked at a fixed address:\n"
      << text;
  std::size_t needed = 0;
  for (std::size_t at = text.find("(NEEDED)"); at != std::string::npos;
       at = text.find("(NEEDED)", at + 1)) {
    const std::size_t open = text.find('[', at);
    const std::string name = text.substr(open + 1, text.find(']', open) - open - 1);
    ++needed;
    EXPECT_TRUE(name.rfind("libc.so", 0) == 0 || name.rfind("libm.so", 0) == 0 ||
                name.rfind("libmetis.so", 0) == 0 || name.rfind("ld-linux", 0) == 0)
        << name;
  }
  EXPECT_GE(needed, 2u) << text;
}
#endif

}  // namespace
}  // namespace smap::cli
