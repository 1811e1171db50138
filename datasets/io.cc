#include "smap/datasets/io.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "smap/datasets/g2o.h"
#include "smap/datasets/isam.h"
#include "smap/datasets/line_scanner.h"
#include "smap/datasets/parse_error.h"
#include "smap/datasets/toro.h"

namespace smap::datasets {

namespace {

bool ends_with(std::string_view s, std::string_view suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t k = 0; k < suffix.size(); ++k) {
    const unsigned char a = static_cast<unsigned char>(s[s.size() - suffix.size() + k]);
    if (std::tolower(a) != static_cast<unsigned char>(suffix[k])) return false;
  }
  return true;
}

Format format_from_name(std::string_view name) {
  if (ends_with(name, ".g2o")) return Format::kG2o;
  if (ends_with(name, ".graph")) return Format::kToro;
  if (ends_with(name, ".isam.txt") || ends_with(name, ".isam")) return Format::kIsam;
  return Format::kAuto;
}

Format format_from_tag(std::string_view tag) {
  if (is_g2o_tag(tag)) return Format::kG2o;
  if (tag == "VERTEX2") return Format::kToro;
  for (const std::string_view t : {"ODOMETRY", "Constraint2", "LANDMARK", "EDGE3"}) {
    if (tag == t) return Format::kIsam;
  }
  return Format::kAuto;
}

std::string system_error_text(int error) { return std::strerror(error); }

std::string read_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw ParseError(path, 0, "cannot read: is a directory");
  }
  // A device (/dev/zero, /dev/urandom, a terminal) or a socket has no end a graph file
  // has: refused before opening it, which could block.
  struct stat info {};
  const bool known = ::stat(path.c_str(), &info) == 0;
  if (known) {
    if (S_ISCHR(info.st_mode)) {
      throw ParseError(path, 0, "cannot read: not a regular file (a character device)");
    }
    if (S_ISBLK(info.st_mode)) {
      throw ParseError(path, 0, "cannot read: not a regular file (a block device)");
    }
    if (S_ISSOCK(info.st_mode)) {
      throw ParseError(path, 0, "cannot read: not a regular file (a socket)");
    }
  }
  const bool stream = known && S_ISFIFO(info.st_mode);
  errno = 0;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"),
                                                       &std::fclose);
  if (!file) throw ParseError(path, 0, "cannot open: " + system_error_text(errno));
  std::string text;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec) text.reserve(static_cast<std::size_t>(size));
  char buffer[1 << 16];
  // A pipe or FIFO may never end: its lines and its total are bounded.
  std::size_t line = 1;
  std::size_t line_start = 0;
  while (true) {
    const std::size_t n = std::fread(buffer, 1, sizeof buffer, file.get());
    text.append(buffer, n);
    if (stream) {
      for (std::size_t k = text.size() - n; k < text.size(); ++k) {
        if (text[k] == '\n') {
          ++line;
          line_start = k + 1;
        }
      }
      if (text.size() - line_start > kMaxStreamLineBytes) {
        throw ParseError(path, line,
                         "line longer than " + std::to_string(kMaxStreamLineBytes) +
                             " bytes, the limit for a pipe or FIFO (not a graph file?)");
      }
      if (text.size() > kMaxStreamBytes) {
        throw ParseError(path, 0,
                         "more than " + std::to_string(kMaxStreamBytes) +
                             " bytes, the limit for a pipe or FIFO (save it to a file)");
      }
    }
    if (n < sizeof buffer) break;
  }
  if (std::ferror(file.get()) != 0) {
    throw ParseError(path, 0, "cannot read: " + system_error_text(errno));
  }
  return text;
}

/// The file a write to `path` replaces: `path` itself or, when it is a symbolic link, the
/// file its chain of links names (which need not exist yet), so that the link stays a link.
std::string write_target(const std::string& path) {
  namespace fs = std::filesystem;
  fs::path target = path;
  for (int hops = 0; hops < 40; ++hops) {
    std::error_code ec;
    if (!fs::is_symlink(fs::symlink_status(target, ec))) return target.string();
    const fs::path next = fs::read_symlink(target, ec);
    if (ec) throw std::runtime_error("cannot write " + path + ": " + ec.message());
    target = next.is_absolute() ? next : target.parent_path() / next;
  }
  throw std::runtime_error("cannot write " + path + ": too many levels of symbolic links");
}

/// Blocks the termination signals a user sends (SIGINT, SIGTERM, SIGHUP, SIGQUIT) in the
/// calling thread while alive; one that arrives meanwhile is delivered when the old mask
/// is restored, after the temporary file is renamed into place or removed.
class SignalsBlocked {
 public:
  SignalsBlocked() {
    sigset_t set;
    sigemptyset(&set);
    for (const int signal : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) sigaddset(&set, signal);
    ::pthread_sigmask(SIG_BLOCK, &set, &old_);
  }
  ~SignalsBlocked() { ::pthread_sigmask(SIG_SETMASK, &old_, nullptr); }
  SignalsBlocked(const SignalsBlocked&) = delete;
  SignalsBlocked& operator=(const SignalsBlocked&) = delete;

 private:
  sigset_t old_;
};

/// Why an existing file of this mode cannot be replaced; nullptr for a regular file.
const char* not_replaceable(mode_t mode) {
  if (S_ISREG(mode)) return nullptr;
  if (S_ISDIR(mode)) return "is a directory";
  if (S_ISFIFO(mode)) return "not a regular file (a FIFO)";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "not a regular file (a device)";
  if (S_ISSOCK(mode)) return "not a regular file (a socket)";
  return "not a regular file";
}

}  // namespace

const char* to_string(Format format) {
  switch (format) {
    case Format::kAuto:
      return "auto";
    case Format::kG2o:
      return "g2o";
    case Format::kToro:
      return "toro";
    case Format::kIsam:
      return "isam";
  }
  return "?";
}

Format parse_format(std::string_view name) {
  for (const Format f : {Format::kAuto, Format::kG2o, Format::kToro, Format::kIsam}) {
    if (name == to_string(f)) return f;
  }
  throw std::invalid_argument("unknown format '" + std::string(name) +
                              "' (auto, g2o, toro or isam)");
}

Format detect_format(std::string_view text, const std::string& name) {
  const Format by_name = format_from_name(name);
  if (by_name != Format::kAuto) return by_name;
  LineScanner in(text, name);
  std::size_t first_line = 0;
  std::string first_tag;
  std::size_t edge2_line = 0;
  while (in.next_line()) {
    const Format f = format_from_tag(in.tag());
    if (f != Format::kAuto) return f;
    if (in.tag() == "EDGE2" && edge2_line == 0) edge2_line = in.line();
    if (first_line == 0) {
      first_line = in.line();
      first_tag = std::string(in.tag());
    }
  }
  if (first_line == 0) throw ParseError(name, 0, "empty file: no vertex or edge lines");
  if (edge2_line != 0) {
    throw ParseError(name, edge2_line,
                     "cannot tell TORO from iSAM: EDGE2 is a tag of both (with different "
                     "information layouts); name the file .graph or .isam.txt, or give the "
                     "format");
  }
  throw ParseError(name, first_line, "cannot tell the format: no g2o, TORO or iSAM tag",
                   printable_token(first_tag));
}

Graph parse_graph(std::string_view text, const std::string& name, const ReadOptions& options,
                  ReadReport* report) {
  ReadReport local;
  ReadReport& r = report != nullptr ? *report : local;
  r = ReadReport{};
  r.bytes = text.size();
  r.format = options.format != Format::kAuto ? options.format : detect_format(text, name);
  switch (r.format) {
    case Format::kG2o:
      return parse_g2o(text, name, options, r);
    case Format::kToro:
      return parse_toro(text, name, options, r);
    case Format::kIsam:
      return parse_isam(text, name, options, r);
    case Format::kAuto:
      break;
  }
  throw std::logic_error("parse_graph: no format");
}

Graph read_graph(const std::string& path, const ReadOptions& options, ReadReport* report) {
  const std::string text = read_file(path);
  return parse_graph(text, path, options, report);
}

std::string format_graph(const Graph& graph, Format format) {
  switch (format) {
    case Format::kAuto:
    case Format::kG2o:
      return format_g2o(graph);
    case Format::kToro:
      return format_toro(graph);
    case Format::kIsam:
      break;
  }
  throw std::invalid_argument("writing iSAM text is not supported (write g2o or TORO)");
}

void write_graph(const Graph& graph, const std::string& path, Format format) {
  if (format == Format::kAuto) {
    format = format_from_name(path) == Format::kToro ? Format::kToro : Format::kG2o;
  }
  write_text_file(path, format_graph(graph, format));
}

void write_text_file(const std::string& path, std::string_view text) {
  // Only a regular file is replaced: renaming over a directory fails, and over a FIFO or a
  // device (/dev/stdout, /dev/null) it would put a plain file in its place.
  const std::string target = write_target(path);
  struct stat existing {};
  const bool exists = ::stat(target.c_str(), &existing) == 0;
  if (exists) {
    if (const char* why = not_replaceable(existing.st_mode)) {
      throw std::runtime_error("cannot write " + path + ": " + why);
    }
  }

  // A temporary file in the target's directory (same file system, so rename() is atomic),
  // renamed over the target once complete: a process that ends in the middle leaves the
  // old file whole. It is not fsync()ed: that is durability against a crash of the system,
  // not of the process, and cost 1-5 ms a file (up to a fifth of a small graph's `smap
  // solve -o`; bench/RESULTS.md "Process start"). Created exclusively; the umask applies to its
  // mode as to any new file, and a file it replaces passes on its permission bits.
  static std::atomic<unsigned> counter{0};
  const SignalsBlocked blocked;  // from here until the temporary file is renamed or removed
  std::string temp;
  int fd = -1;
  for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
    temp = target + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
    fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && errno != EEXIST) break;
  }
  if (fd < 0) {
    throw std::runtime_error("cannot write " + path + ": " + system_error_text(errno));
  }
  const auto fail = [&](const char* what) {
    const int error = errno;
    ::close(fd);
    ::unlink(temp.c_str());
    throw std::runtime_error(std::string("cannot ") + what + " " + path + ": " +
                             system_error_text(error));
  };
  if (exists && ::fchmod(fd, existing.st_mode & 0777) != 0) fail("set the mode of");
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("write");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) {
    const int error = errno;
    ::unlink(temp.c_str());
    throw std::runtime_error("cannot write " + path + ": " + system_error_text(error));
  }
  if (std::rename(temp.c_str(), target.c_str()) != 0) {
    const int error = errno;
    ::unlink(temp.c_str());
    throw std::runtime_error("cannot rename into " + path + ": " + system_error_text(error));
  }
}

}  // namespace smap::datasets
