// The `smap` command's heap: reserved once and backed by transparent huge pages.
// perf on `smap solve killian.g2o` (5 489 poses): a third of the wall time was the kernel
// faulting in the heap 4 KiB at a time (6 470 faults for a 30 MB peak), and glibc handed
// every buffer over 128 KiB (Jacobians, CHOLMOD's factors) to its own mmap, so each solve
// faulted them in afresh. One 1 GiB stretch of heap, advised MADV_HUGEPAGE, keeps those
// buffers in the heap and faults it in 2 MiB at a time: 305 faults, and 0.49 of the wall
// time on killian (bench/RESULTS.md, "The heap"). Only the CLI does this: the libraries
// and the Python module leave their host's allocator alone.
#pragma once

#include <string>

namespace smap::cli {

/// What reserve_heap() did, for `smap --version`.
struct HeapReservation {
  bool reserved = false;    ///< the stretch was added to the heap
  bool huge_pages = false;  ///< and madvise(MADV_HUGEPAGE) accepted it
  std::string why_not;      ///< why not reserved, or why not advised
};

/// Grows the heap once by a stretch of address space (untouched pages cost no memory),
/// advises it MADV_HUGEPAGE and keeps buffers up to 32 MiB in it; called first in main().
/// Leaves the allocator alone under an address-space limit (ulimit -v: the stretch would
/// count against it), when the user has set GLIBC_TUNABLES, and in sanitizer builds.
HeapReservation reserve_heap();

/// The result of the first reserve_heap() call (not reserved before it).
const HeapReservation& heap_reservation();

/// "1 GiB reserved, MADV_HUGEPAGE (transparent huge pages: madvise)", or why not: the
/// kernel's mode is read from /sys/kernel/mm/transparent_hugepage/enabled ("never" makes
/// the advice a no-op).
std::string describe(const HeapReservation& reservation);

}  // namespace smap::cli
