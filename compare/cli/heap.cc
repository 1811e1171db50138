#include "smap/compare/cli/heap.h"

#include "smap/compare/resources.h"

#include <malloc.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <utility>

namespace smap::cli {

namespace {

// 1 GiB of address space: every shared graph solves within it (city10000 peaks at 64 MB);
// a larger run grows the heap past it as before, in 4 KiB pages.
constexpr std::size_t kReserveBytes = std::size_t{1} << 30;
// glibc's ceiling for M_MMAP_THRESHOLD on 64-bit (HEAP_MAX_SIZE / 2); larger buffers are
// still mapped on their own.
constexpr int kMmapThresholdBytes = 32 << 20;
constexpr int kDefaultTopPadBytes = 128 << 10;  // glibc's DEFAULT_TOP_PAD

// The kernel backs a whole, aligned stretch of this size with one huge page.
std::uintptr_t huge_page_bytes() {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/hpage_pmd_size");
  unsigned long long bytes = 0;
  if (in >> bytes && bytes >= 4096 && (bytes & (bytes - 1)) == 0) return bytes;
  return std::uintptr_t{2} << 20;
}

HeapReservation not_reserved(std::string why) { return {false, false, std::move(why)}; }

void* spacer = nullptr;  // the block align_free_top() keeps for the life of the process

// Takes a block larger than any free chunk at start-up (so from the heap's free top, which
// glibc first extends by the request plus M_TOP_PAD if it is smaller) and frees it again;
// its address, or nullptr if malloc failed. volatile keeps the compiler from eliding the pair.
void* probe_top() {
  void* volatile probe = std::malloc(std::size_t{256} << 10);
  void* const address = probe;
  std::free(probe);
  return address;
}

// The heap's free top starts where the heap ended before the reservation, rarely on a huge
// page's boundary, and the stretch up to the first boundary would be faulted in 4 KiB at a
// time (350 of intel_943's 560 faults). A block that ends exactly on the boundary, taken
// once and never touched (malloc writes only the header, in a page already in use), moves
// the free top there. glibc's chunks: a 16-byte header before the pointer malloc returns,
// and malloc(n) takes n + 8 rounded up to 16 bytes.
void align_free_top(std::uintptr_t boundary) {
  constexpr std::uintptr_t kHeader = 2 * sizeof(std::size_t);
  void* const probe = probe_top();
  if (probe == nullptr) return;
  const std::uintptr_t top = reinterpret_cast<std::uintptr_t>(probe) - kHeader;
  const std::uintptr_t aligned = (top + 2 * kHeader + boundary - 1) & ~(boundary - 1);
  spacer = std::malloc(aligned - top - sizeof(std::size_t));
  // Anything else than the probe's place means the layout is not as assumed: undo.
  if (spacer != probe) {
    std::free(spacer);
    spacer = nullptr;
  }
}

// Grows the heap by the stretch, advises it and aligns its free top; M_TOP_PAD is back at
// glibc's default afterwards.
HeapReservation grow_and_advise() {
  if (::mallopt(M_TOP_PAD, static_cast<int>(kReserveBytes)) == 0) {
    return not_reserved("mallopt() refused");
  }
  auto* const before = static_cast<char*>(::sbrk(0));
  const bool allocated = probe_top() != nullptr;
  ::mallopt(M_TOP_PAD, kDefaultTopPadBytes);
  auto* const after = static_cast<char*>(::sbrk(0));
  if (!allocated || after - before < static_cast<std::ptrdiff_t>(kReserveBytes)) {
    return not_reserved("the kernel refused to grow the heap by 1 GiB");
  }
  const auto page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  const std::uintptr_t first = (reinterpret_cast<std::uintptr_t>(before) + page - 1) & ~(page - 1);
  const std::uintptr_t end = reinterpret_cast<std::uintptr_t>(after);
  // EINVAL where the kernel has no transparent huge pages: the heap stays reserved, and
  // still spares the re-faulting of buffers freed and allocated again.
  if (::madvise(reinterpret_cast<void*>(first), end - first, MADV_HUGEPAGE) != 0) {
    return {true, false, std::string("madvise(MADV_HUGEPAGE): ") + std::strerror(errno)};
  }
  align_free_top(huge_page_bytes());
  return {true, true, ""};
}

// compare::reset_peak_rss() before each run: from the second on, the memory the runs before
// freed goes back to the kernel (malloc_trim: the heap shrinks to what is in use, and its
// free chunks are dropped with MADV_DONTNEED), and a fresh stretch is reserved, so that a
// run's peak does not count what an earlier one freed (a batch solve after the EKF on
// input_M3500: 462 MB, not 29) and every run starts from the same kind of heap. Before the
// first run the free memory is the reader's, which glibc's defaults keep as well; dropping
// it would only make the solver fault those pages in again, 4 KiB at a time.
void renew() {
  static bool first = true;
  if (first) {
    first = false;
    return;
  }
  std::free(spacer);
  spacer = nullptr;
  ::malloc_trim(0);
  static_cast<void>(grow_and_advise());  // refused: the heap grows as glibc's defaults say
}

HeapReservation& state() {
  static HeapReservation reservation{false, false, "reserve_heap() not called"};
  return reservation;
}

HeapReservation reserve() {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  return not_reserved("a sanitizer's allocator");
#else
  if (std::getenv("GLIBC_TUNABLES") != nullptr) return not_reserved("GLIBC_TUNABLES is set");
  rlimit limit{};
  if (::getrlimit(RLIMIT_AS, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY) {
    return not_reserved("an address-space limit (ulimit -v) is set");
  }
  // Freed memory stays in the heap (trimmed back to the kernel, it would be faulted in
  // again; compare::reset_peak_rss() hands it back between runs), and buffers up to
  // 32 MiB come from it instead of a mapping of their own.
  if (::mallopt(M_TRIM_THRESHOLD, INT_MAX) == 0 ||
      ::mallopt(M_MMAP_THRESHOLD, kMmapThresholdBytes) == 0) {
    return not_reserved("mallopt() refused");
  }
  HeapReservation reservation = grow_and_advise();
  if (reservation.reserved) compare::free_memory_release() = renew;
  return reservation;
#endif
}

std::string transparent_huge_page_mode() {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string line;
  if (!std::getline(in, line)) return "unknown";
  const std::size_t open = line.find('[');
  const std::size_t close = line.find(']', open);
  if (open == std::string::npos || close == std::string::npos) return "unknown";
  return line.substr(open + 1, close - open - 1);
}

}  // namespace

HeapReservation reserve_heap() {
  static const bool once = (state() = reserve(), true);
  static_cast<void>(once);
  return state();
}

const HeapReservation& heap_reservation() { return state(); }

std::string describe(const HeapReservation& reservation) {
  if (!reservation.reserved) return "not reserved (" + reservation.why_not + ")";
  if (!reservation.huge_pages) return "1 GiB reserved, 4 KiB pages (" + reservation.why_not + ")";
  return "1 GiB reserved, MADV_HUGEPAGE (transparent huge pages: " + transparent_huge_page_mode() +
         ")";
}

}  // namespace smap::cli
