// Interrupting smap: SIGINT or SIGTERM during a solve stops the solver at its next poll,
// writes no output, leaves no temporary file and exits 128 + signal with one line; a
// termination signal during write_graph waits for the rename, so the target is the
// complete new file and no PATH.tmp.* is left. The signal is sent when the run is seen
// to be under way (its first progress line, the temporary file appearing), never after
// a sleep.
#include <signal.h>
#include <sys/inotify.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "smap/datasets/io.h"
#include "support.h"

namespace smap::reliability {
namespace {

namespace ds = smap::datasets;

/// A pose chain of `poses` poses on a circle with a loop closure from every pose to the
/// one `back` before it: the EKF's updates are O(n²) each, so it runs for many seconds.
/// Vertices at x = k, or all at the origin (`at_origin`: a start far from the optimum).
// A chain of unit steps that turn by `turn` radians each, with a closure from every pose to
// the one `back` steps later (its exact relative pose); nodes along the x axis or, with
// at_origin, all at the origin.
std::string chain_with_closures(int poses, int back, bool at_origin = false, double turn = 0.0) {
  // The relative pose of `back` consecutive steps: Σ_j R(j·turn)·(1, 0), heading back·turn.
  double dx = 0;
  double dy = 0;
  for (int j = 0; j < back; ++j) {
    dx += std::cos(j * turn);
    dy += std::sin(j * turn);
  }
  const double dtheta = std::remainder(back * turn, 2 * M_PI);
  std::string text;
  text.reserve(static_cast<std::size_t>(poses) * 200);
  char line[256];
  for (int k = 0; k < poses; ++k) {
    std::snprintf(line, sizeof line, "VERTEX_SE2 %d %d 0 0\n", k, at_origin ? 0 : k);
    text += line;
  }
  for (int k = 1; k < poses; ++k) {
    std::snprintf(line, sizeof line, "EDGE_SE2 %d %d 1 0 %.17g 100 0 0 100 0 1000\n", k - 1, k,
                  turn);
    text += line;
    if (k >= back) {
      std::snprintf(line, sizeof line, "EDGE_SE2 %d %d %.17g %.17g %.17g 100 0 0 100 0 1000\n",
                    k - back, k, dx, dy, dtheta);
      text += line;
    }
  }
  return text;
}

/// `smap ARGS` with stderr on a pipe read here: waits for the first stderr line that
/// contains `marker`, sends `signal`, then collects the rest and the exit status.
struct Interrupted {
  int exit_code = -1;
  int signal = 0;
  bool saw_marker = false;
  std::string out;  ///< stdout: the summary a finished run prints, so empty when it stopped
  std::string err;
};

Interrupted interrupt_smap(const std::vector<std::string>& args, const std::string& marker,
                           int signal) {
  Interrupted result;
  int err_pipe[2];
  int out_pipe[2];
  if (::pipe(err_pipe) != 0 || ::pipe(out_pipe) != 0) {
    ADD_FAILURE() << "pipe failed";
    return result;
  }
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(err_pipe[1], STDERR_FILENO);
    ::dup2(out_pipe[1], STDOUT_FILENO);
    for (const int fd : {err_pipe[0], err_pipe[1], out_pipe[0], out_pipe[1]}) ::close(fd);
    std::vector<std::string> copies = args;
    std::vector<char*> argv;
    std::string program = SMAP_EXECUTABLE;
    argv.push_back(program.data());
    for (std::string& a : copies) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(err_pipe[1]);
  ::close(out_pipe[1]);
  char buffer[4096];
  while (true) {
    const ssize_t n = ::read(err_pipe[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    result.err.append(buffer, static_cast<std::size_t>(n));
    if (!result.saw_marker && result.err.find(marker) != std::string::npos) {
      result.saw_marker = true;
      ::kill(pid, signal);
    }
  }
  ::close(err_pipe[0]);
  // A few hundred bytes at most (the summary), which fit in the pipe meanwhile.
  while (true) {
    const ssize_t n = ::read(out_pipe[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    result.out.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(out_pipe[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
  return result;
}

class Interrupt : public TempDir {};

TEST_F(Interrupt, SigintDuringTheFilterExits130WritingNothing) {
  const std::string graph = write("big.g2o", chain_with_closures(1500, 10));
  const std::string out = (dir_ / "out.g2o").string();
  const std::string tum = (dir_ / "out.tum").string();
  const Interrupted r = interrupt_smap({"solve", graph, "--solver", "ekf", "-o", out, "--tum", tum},
                                       "smap: ekf: ", SIGINT);
  ASSERT_TRUE(r.saw_marker) << r.err;
  EXPECT_EQ(r.out, "") << "the solver ran to its end instead of stopping";
  EXPECT_EQ(r.signal, 0);
  EXPECT_EQ(r.exit_code, 130) << r.err;
  ASSERT_GE(r.err.size(), 18u);
  EXPECT_EQ(r.err.substr(r.err.size() - 18), "smap: interrupted\n") << r.err;
  EXPECT_EQ(entries(), std::vector<std::string>{"big.g2o"});
}

TEST_F(Interrupt, SigtermDuringTheFilterExits143LeavingTheUsersFileAsItWas) {
  const std::string graph = write("big.g2o", chain_with_closures(1500, 10));
  const std::string old = "VERTEX_SE2 0 0 0 0\n";
  const std::string out = write("out.g2o", old);
  const Interrupted r =
      interrupt_smap({"solve", graph, "--solver", "iekf", "-o", out}, "smap: iekf: ", SIGTERM);
  ASSERT_TRUE(r.saw_marker) << r.err;
  EXPECT_EQ(r.out, "") << "the solver ran to its end instead of stopping";
  EXPECT_EQ(r.exit_code, 143) << r.err;
  ASSERT_GE(r.err.size(), 17u);
  EXPECT_EQ(r.err.substr(r.err.size() - 17), "smap: terminated\n") << r.err;
  EXPECT_EQ(entries(), (std::vector<std::string>{"big.g2o", "out.g2o"}));
  EXPECT_EQ(slurp(out), old);
}

TEST_F(Interrupt, SigintDuringTheBatchSolveExits130WritingNothing) {
  // Every pose starts at the origin of a chain that turns: far from the optimum and not
  // linear, so Gauss–Newton needs several iterations, each a second's fraction on 40 000
  // poses, and the first progress line comes after a second. (On a straight chain one
  // Gauss–Newton step from the origin is exact.)
  const std::string graph = write("big.g2o", chain_with_closures(40000, 50, true, 0.05));
  const std::string out = (dir_ / "out.g2o").string();
  const Interrupted r = interrupt_smap(
      {"solve", graph, "--solver", "batch", "--init", "file", "-o", out}, "smap: batch: ", SIGINT);
  ASSERT_TRUE(r.saw_marker) << r.err;
  EXPECT_EQ(r.out, "") << "the solver ran to its end instead of stopping";
  EXPECT_EQ(r.exit_code, 130) << r.err;
  ASSERT_GE(r.err.size(), 18u);
  EXPECT_EQ(r.err.substr(r.err.size() - 18), "smap: interrupted\n") << r.err;
  EXPECT_EQ(entries(), std::vector<std::string>{"big.g2o"});
}

TEST_F(Interrupt, SigintDuringCompareWritesNoReport) {
  const std::string graph = write("big.g2o", chain_with_closures(1500, 10));
  const std::string out = (dir_ / "report").string();
  const std::string json = (dir_ / "report.json").string();
  const Interrupted r =
      interrupt_smap({"compare", graph, "--solvers", "ekf,batch", "--json", json, "--csv", out},
                     "smap: ekf: ", SIGINT);
  ASSERT_TRUE(r.saw_marker) << r.err;
  EXPECT_EQ(r.exit_code, 130) << r.err;
  EXPECT_EQ(r.out, "") << "the comparison ran to its end instead of stopping";
  EXPECT_EQ(r.err.substr(r.err.size() - 18), "smap: interrupted\n") << r.err;
  EXPECT_EQ(entries(), std::vector<std::string>{"big.g2o"});
}

TEST_F(Interrupt, SigintDuringTheOnlineComparisonWritesNoReport) {
  const std::string graph = write("big.g2o", chain_with_closures(600, 10));
  const std::string out = (dir_ / "report").string();
  const Interrupted r = interrupt_smap(
      {"compare", graph, "--solvers", "ekf,batch", "--online", "--every", "1", "--out", out},
      "smap: online: ", SIGINT);
  ASSERT_TRUE(r.saw_marker) << r.err;
  EXPECT_EQ(r.exit_code, 130) << r.err;
  EXPECT_EQ(r.err.substr(r.err.size() - 18), "smap: interrupted\n") << r.err;
  EXPECT_EQ(entries(), std::vector<std::string>{"big.g2o"});
}

TEST_F(Interrupt, TerminationSignalDuringWriteGraphWaitsForTheRename) {
  // The child writes a 40 MB graph with the default disposition of SIGTERM (which ends
  // the process); the parent sends SIGTERM as soon as the temporary file is created.
  const ds::Graph graph = pose_chain(300000);
  const std::string expected = ds::format_graph(graph);
  const std::string path = (dir_ / "out.g2o").string();
  const int watch = ::inotify_init1(IN_CLOEXEC);
  ASSERT_GE(watch, 0);
  ASSERT_GE(::inotify_add_watch(watch, dir_.c_str(), IN_CREATE), 0);
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::signal(SIGTERM, SIG_DFL);
    ds::write_graph(graph, path);
    ::_exit(0);
  }
  bool signalled = false;
  char buffer[4096];
  while (!signalled) {
    const ssize_t n = ::read(watch, buffer, sizeof buffer);
    if (n <= 0) break;
    for (ssize_t at = 0; at < n;) {
      const auto* event = reinterpret_cast<const inotify_event*>(buffer + at);
      if (event->len > 0 && std::string(event->name).find("out.g2o.tmp.") == 0) {
        ::kill(pid, SIGTERM);
        signalled = true;
      }
      at += static_cast<ssize_t>(sizeof(inotify_event) + event->len);
    }
  }
  ::close(watch);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  ASSERT_TRUE(signalled);
  // Killed by the signal once it was unblocked, after the rename: the whole new file.
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGTERM);
  EXPECT_EQ(entries(), std::vector<std::string>{"out.g2o"});
  EXPECT_TRUE(slurp(path) == expected) << "the target is not the complete new text";
}

}  // namespace
}  // namespace smap::reliability
