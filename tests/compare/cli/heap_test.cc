// The `smap` command reserves its heap once, in transparent huge pages (compare/cli/heap.h):
// `smap --version` says so, the reservation stays out of the way of an address-space
// limit and of the user's own GLIBC_TUNABLES, costs no resident memory, leaves every
// result as it was, and keeps each run's peak memory its own when one process runs several.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "smap/tests/compare/cli_support.h"

namespace smap::cli {
namespace {

using testing::Outcome;

class SmapHeap : public testing::SmapCliTest {
 protected:
  /// The peak resident memory (MB) of each run of `smap compare ARGS --json FILE`, in order.
  std::vector<double> run_peaks(const std::string& args, const std::string& name) {
    const std::string json = (dir_ / name).string();
    const Outcome r = run(args + " --json '" + json + "'", "-u GLIBC_TUNABLES");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    std::vector<double> peaks;
    if (r.exit_code != 0) return peaks;
    const nlohmann::json report = nlohmann::json::parse(slurp(json));
    for (const nlohmann::json& one : report.at("runs")) {
      peaks.push_back(one.at("peak_rss_bytes").get<double>() / 1e6);
    }
    return peaks;
  }
};

/// The "heap …" line of `smap --version`.
std::string heap_of(const Outcome& r) {
  const std::size_t at = r.out.find("\nheap ");
  if (at == std::string::npos) return "";
  return r.out.substr(at + 1, r.out.find('\n', at + 1) - at - 1);
}

/// A value of smap solve's summary: the text after "KEY " up to the line's end.
std::string summary_value(const std::string& out, const std::string& key) {
  const std::size_t at = out.find("\n" + key + " ");
  if (at == std::string::npos) return "";
  const std::size_t from = out.find_first_not_of(' ', at + key.size() + 1);
  return out.substr(from, out.find('\n', from) - from);
}

// A loop of four poses: small, so the reserved gibibyte is nearly all untouched.
constexpr const char* kLoop =
    "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1.1 0 1.6\nVERTEX_SE2 2 1 1 3.1\nVERTEX_SE2 3 0 0.9 -1.5\n"
    "EDGE_SE2 0 1 1 0 1.5708 100 0 0 100 0 400\nEDGE_SE2 1 2 1.2 0.1 1.5 100 0 0 100 0 400\n"
    "EDGE_SE2 2 3 0.9 -0.1 1.6 100 0 0 100 0 400\nEDGE_SE2 3 0 1.05 0.05 1.62 100 0 0 100 0 400\n";

/// The address-space limit this test (and the smap it starts) runs under, if any.
std::optional<rlim_t> address_space_limit() {
  rlimit limit{};
  if (::getrlimit(RLIMIT_AS, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY) return std::nullopt;
  return limit.rlim_cur;
}

TEST_F(SmapHeap, VersionSaysWhetherTheHeapIsReserved) {
  const std::string heap = heap_of(run("--version", "-u GLIBC_TUNABLES"));
#if SMAP_CLI_SANITIZED
  EXPECT_EQ(heap, "heap not reserved (a sanitizer's allocator)");
#else
  if (address_space_limit()) {
    EXPECT_EQ(heap, "heap not reserved (an address-space limit (ulimit -v) is set)");
    return;
  }
  // The advice itself depends on the kernel; the reservation does not.
  EXPECT_EQ(heap.rfind("heap 1 GiB reserved, ", 0), 0u) << heap;
#endif
}

TEST_F(SmapHeap, LeavesAnAddressSpaceLimitAndTheUsersTunablesAlone) {
#if SMAP_CLI_SANITIZED
  GTEST_SKIP() << "the sanitizer's allocator is never reserved";
#endif
  // prlimit (util-linux) sets RLIMIT_AS for the command it runs, as `ulimit -v` does: 4 GiB,
  // or the limit this test already runs under (which it may not raise).
  const rlim_t bytes =
      std::min<rlim_t>(address_space_limit().value_or(rlim_t{4} << 30), rlim_t{4} << 30);
  const Outcome limited =
      run("--version", "-u GLIBC_TUNABLES prlimit --as=" + std::to_string(bytes));
  ASSERT_EQ(limited.exit_code, 0) << limited.err;
  EXPECT_EQ(heap_of(limited), "heap not reserved (an address-space limit (ulimit -v) is set)");
  const Outcome tuned = run("--version", "GLIBC_TUNABLES=glibc.malloc.tcache_count=7");
  ASSERT_EQ(tuned.exit_code, 0) << tuned.err;
  EXPECT_EQ(heap_of(tuned), "heap not reserved (GLIBC_TUNABLES is set)");
}

TEST_F(SmapHeap, TheReservationCostsNoResidentMemoryAndChangesNoResult) {
  const std::string graph = write("loop.g2o", kLoop);
  // From the file's values, which are off: the solver iterates.
  const std::string args = "solve '" + graph + "' --solver batch --init file";
  const Outcome reserved = run(args, "-u GLIBC_TUNABLES");
  const Outcome plain = run(args, "GLIBC_TUNABLES=glibc.malloc.tcache_count=7");
  ASSERT_EQ(reserved.exit_code, 0) << reserved.err;
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  // The same allocations in the same order: the optimum to every printed digit.
  const std::string chi2 = summary_value(reserved.out, "chi2");
  ASSERT_FALSE(chi2.empty()) << reserved.out;
  EXPECT_EQ(chi2, summary_value(plain.out, "chi2"));
  EXPECT_NE(summary_value(reserved.out, "iterations").rfind("0 ", 0), 0u) << reserved.out;
  EXPECT_EQ(summary_value(reserved.out, "iterations"), summary_value(plain.out, "iterations"));
  // Peak resident memory counts touched pages only: far below the 1 GiB reserved (a
  // sanitizer build's shadow memory alone is ~100 MB), and within a few huge pages of the
  // run without it.
  const double peak = std::stod(summary_value(reserved.out, "peak memory"));
  const double plain_peak = std::stod(summary_value(plain.out, "peak memory"));
  EXPECT_LT(peak, 256.0) << reserved.out;
  EXPECT_LT(peak, plain_peak + 16.0) << reserved.out << plain.out;
}

TEST_F(SmapHeap, EachRunOfOneProcessCountsItsOwnPeak) {
#if SMAP_CLI_SANITIZED
  GTEST_SKIP() << "a sanitizer's allocator holds freed memory in quarantine";
#endif
  // 800 poses: the EKF's dense covariance and its working copies (a peak of ~35 MB) come
  // and go within the process before the batch solve, which needs less than half of it.
  const std::string world = "compare --world manhattan --poses 800";
  const std::vector<double> after_ekf = run_peaks(world + " --solvers ekf,batch", "both.json");
  const std::vector<double> batch = run_peaks(world + " --solvers batch", "alone.json");
  ASSERT_EQ(after_ekf.size(), 2u);
  ASSERT_EQ(batch.size(), 1u);
  EXPECT_LT(after_ekf[1], 0.6 * after_ekf[0])
      << "ekf " << after_ekf[0] << " MB, then batch " << after_ekf[1];
  // What the EKF freed is not the batch solve's: its peak is as when it runs alone, up to
  // the process' own bookkeeping and a few huge pages.
  EXPECT_LT(after_ekf[1], batch[0] + 8.0)
      << "batch after ekf " << after_ekf[1] << " MB, alone " << batch[0];
}

}  // namespace
}  // namespace smap::cli
