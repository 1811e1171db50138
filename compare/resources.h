// Time and memory of one solver run inside a process that runs several: CPU time of the
// process, and its peak resident set, which Linux lets us reset between runs
// (/proc/self/clear_refs "5" resets VmHWM, proc(5)) so each run's peak is its own.
#pragma once

#include <sys/resource.h>
#include <time.h>

#include <cstddef>
#include <fstream>
#include <functional>
#include <string>

namespace smap::compare {

/// CPU time (user + system, all threads) of this process, seconds.
inline double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// What reset_peak_rss() calls first to hand memory the allocator holds free back to the
/// kernel. Empty by default: glibc's defaults unmap large blocks when they are freed and
/// trim the heap's top. A program that keeps its freed memory sets its own (the `smap`
/// command, whose heap never shrinks by itself: compare/cli/heap.h).
inline std::function<void()>& free_memory_release() {
  static std::function<void()> release;
  return release;
}

/// Resets the kernel's peak-RSS mark to the current RSS; false where not supported.
/// Where the program keeps freed memory, it goes back to the kernel first: resident, it
/// would count in the next run's peak (a batch solve after the EKF on input_M3500: 462 MB
/// instead of 29 MB).
inline bool reset_peak_rss() {
  if (free_memory_release()) free_memory_release()();
  std::ofstream f("/proc/self/clear_refs");
  if (!f) return false;
  f << "5";
  return static_cast<bool>(f.flush());
}

/// Peak resident set size (VmHWM) since start or the last reset_peak_rss(), bytes;
/// falls back to getrusage's lifetime maximum where /proc is missing.
inline std::size_t peak_rss_bytes() {
  std::ifstream f("/proc/self/status");
  std::string key;
  while (f >> key) {
    if (key == "VmHWM:") {
      std::size_t kib = 0;
      f >> kib;
      return kib * 1024;
    }
    std::getline(f, key);
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<std::size_t>(usage.ru_maxrss) * 1024;
}

/// Current resident set size (VmRSS), bytes; 0 where /proc is missing.
inline std::size_t current_rss_bytes() {
  std::ifstream f("/proc/self/status");
  std::string key;
  while (f >> key) {
    if (key == "VmRSS:") {
      std::size_t kib = 0;
      f >> kib;
      return kib * 1024;
    }
    std::getline(f, key);
  }
  return 0;
}

}  // namespace smap::compare
