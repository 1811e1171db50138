// GTSAM 4.2.0 as a peer of `smap solve --solver batch` in bench/peers.py: reads a g2o pose
// graph, starts from lago (2-D, Carlone et al. RSS 2011) or InitializePose3's chordal
// relaxation (3-D, Carlone et al. ICRA 2015), runs Gauss-Newton with GTSAM's default
// parameters, and writes the input file back with the optimised values in its vertex lines.
//
// Not part of smap's build (GTSAM is no dependency of smap): docs/BENCH.md says how to build
// GTSAM and compile this file against it.
//
//   gtsam_driver INPUT.g2o OUTPUT.g2o
//
// stdout, one `key value` per line: dimension, poses, factors, read_s, start (lago,
// lago-spanning-tree, lago-diagonal or chordal), start_s, initial_error, optimizer_s, iterations,
// final_error, wrote. The errors are GTSAM's own (½ Σ of its whitened residuals squared over the
// file's edges and the prior that fixes the gauge), not smap's objective: bench/peers.py scores the
// output with `smap info --json` instead.
#include <gtsam/geometry/Pose2.h>
#include <gtsam/geometry/Pose3.h>
#include <gtsam/nonlinear/GaussNewtonOptimizer.h>
#include <gtsam/nonlinear/NonlinearFactorGraph.h>
#include <gtsam/nonlinear/Values.h>
#include <gtsam/slam/BetweenFactor.h>
#include <gtsam/slam/InitializePose3.h>
#include <gtsam/slam/dataset.h>
#include <gtsam/slam/lago.h>

#include <chrono>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::vector<std::string> read_lines(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  if (in.bad()) throw std::runtime_error(path + ": read error");
  return lines;
}

std::string first_token(const std::string& line) {
  std::istringstream s(line);
  std::string token;
  s >> token;
  return token;
}

/// 2 or 3 from the tags; anything but a 2-D or a 3-D pose graph is refused by line, because
/// lago and InitializePose3 start poses only and readG2o would skip a tag it does not know.
int dimension_of(const std::string& path, const std::vector<std::string>& lines) {
  int dimension = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string tag = first_token(lines[i]);
    if (tag.empty() || tag[0] == '#') continue;
    int here = 0;
    if (tag == "VERTEX_SE2" || tag == "EDGE_SE2") here = 2;
    if (tag == "VERTEX_SE3:QUAT" || tag == "EDGE_SE3:QUAT") here = 3;
    const std::string where = path + ":" + std::to_string(i + 1) + ": ";
    if (here == 0) {
      throw std::runtime_error(where + tag +
                               ": only pose graphs (VERTEX_SE2/EDGE_SE2 or "
                               "VERTEX_SE3:QUAT/EDGE_SE3:QUAT) are driven");
    }
    if (dimension != 0 && here != dimension) {
      throw std::runtime_error(where + tag + ": 2-D and 3-D poses in one file");
    }
    dimension = here;
  }
  if (dimension == 0) throw std::runtime_error(path + ": no vertex or edge lines");
  return dimension;
}

/// The input's lines with each vertex line's values replaced by the estimate (17 digits, so
/// that scoring the file measures the optimiser, not the printing).
void write_result(const std::string& path, const std::vector<std::string>& lines, int dimension,
                  const gtsam::Values& estimate) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  out << std::setprecision(17);
  for (const std::string& line : lines) {
    std::istringstream s(line);
    std::string tag;
    gtsam::Key id = 0;
    s >> tag >> id;
    if (dimension == 2 && tag == "VERTEX_SE2") {
      const gtsam::Pose2& x = estimate.at<gtsam::Pose2>(id);
      out << tag << ' ' << id << ' ' << x.x() << ' ' << x.y() << ' ' << x.theta() << '\n';
    } else if (dimension == 3 && tag == "VERTEX_SE3:QUAT") {
      const gtsam::Pose3& x = estimate.at<gtsam::Pose3>(id);
      const gtsam::Quaternion q = x.rotation().toQuaternion();
      out << tag << ' ' << id << ' ' << x.x() << ' ' << x.y() << ' ' << x.z() << ' ' << q.x() << ' '
          << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
    } else {
      out << line << '\n';
    }
  }
  out.flush();
  if (!out) throw std::runtime_error(path + ": write error");
}

/// The same 2-D graph with every Gaussian noise model replaced by the diagonal of its
/// covariance: lago's linear orientation graph accepts diagonal models only, and files such as
/// intel.g2o carry full 3×3 information matrices. Used for the start alone; Gauss-Newton then
/// runs on the graph as read.
gtsam::NonlinearFactorGraph with_diagonal_models(const gtsam::NonlinearFactorGraph& graph) {
  gtsam::NonlinearFactorGraph diagonal;
  for (const auto& factor : graph) {
    const auto between = boost::dynamic_pointer_cast<gtsam::BetweenFactor<gtsam::Pose2>>(factor);
    const auto gaussian =
        between ? boost::dynamic_pointer_cast<gtsam::noiseModel::Gaussian>(between->noiseModel())
                : nullptr;
    if (!gaussian) {
      diagonal.push_back(factor);
      continue;
    }
    const gtsam::Vector variances = gaussian->covariance().diagonal();
    diagonal.emplace_shared<gtsam::BetweenFactor<gtsam::Pose2>>(
        between->key1(), between->key2(), between->measured(),
        gtsam::noiseModel::Diagonal::Variances(variances));
  }
  return diagonal;
}

int run(const std::string& input, const std::string& output) {
  const Clock::time_point read_start = Clock::now();
  const std::vector<std::string> lines = read_lines(input);
  const int dimension = dimension_of(input, lines);
  const bool is3d = dimension == 3;
  gtsam::NonlinearFactorGraph::shared_ptr graph;
  gtsam::Values::shared_ptr initial;
  boost::tie(graph, initial) = gtsam::readG2o(input, is3d);
  if (initial->empty()) throw std::runtime_error(input + ": no vertices");
  const double read_s = seconds_since(read_start);

  // The gauge: a tight prior on the first pose at the identity, as GTSAM's own lago and
  // chordal examples do (both initialisers expect one; the estimate is then in the frame
  // of that pose, which no relative error can see).
  const gtsam::Key first = initial->keys().front();
  if (is3d) {
    graph->addPrior(first, gtsam::Pose3(),
                    gtsam::noiseModel::Diagonal::Variances(
                        (gtsam::Vector(6) << 1e-6, 1e-6, 1e-6, 1e-4, 1e-4, 1e-4).finished()));
  } else {
    graph->addPrior(first, gtsam::Pose2(),
                    gtsam::noiseModel::Diagonal::Variances(gtsam::Vector3(1e-6, 1e-6, 1e-8)));
  }

  // lago's default spanning tree is the odometric path (an edge between ids i and i + 1 for
  // every pose); where the file lacks one of those (ais2klinik.g2o), the lookup of the missing
  // parent throws, and lago is run again on its minimum spanning tree, which is timed alone.
  std::string start_name = is3d ? "chordal" : "lago";
  Clock::time_point start_start = Clock::now();
  gtsam::Values start;
  if (is3d) {
    start = gtsam::InitializePose3::initialize(*graph);
  } else {
    // lago refuses a full (non-diagonal) noise model; such a file starts from lago on the
    // diagonal models (with_diagonal_models), which is timed as the start.
    bool diagonal_only = true;
    for (const auto& factor : *graph) {
      const auto between = boost::dynamic_pointer_cast<gtsam::BetweenFactor<gtsam::Pose2>>(factor);
      if (between &&
          !boost::dynamic_pointer_cast<gtsam::noiseModel::Diagonal>(between->noiseModel())) {
        diagonal_only = false;
        break;
      }
    }
    const gtsam::NonlinearFactorGraph lago_graph =
        diagonal_only ? *graph : with_diagonal_models(*graph);
    if (!diagonal_only) start_name = "lago-diagonal";
    try {
      start = gtsam::lago::initialize(lago_graph, true);
    } catch (const std::out_of_range&) {
      start_name += "-spanning-tree";
      start_start = Clock::now();
      start = gtsam::lago::initialize(lago_graph, false);
    }
  }
  const double start_s = seconds_since(start_start);

  const Clock::time_point optimizer_start = Clock::now();
  gtsam::GaussNewtonParams params;  // defaults: 100 iterations, relative and absolute 1e-5
  gtsam::GaussNewtonOptimizer optimizer(*graph, start, params);
  const double initial_error = optimizer.error();
  const gtsam::Values result = optimizer.optimize();
  const double optimizer_s = seconds_since(optimizer_start);

  write_result(output, lines, dimension, result);

  std::printf("dimension %d\n", dimension);
  std::printf("poses %zu\n", initial->size());
  std::printf("factors %zu\n", graph->size());
  std::printf("read_s %.6f\n", read_s);
  std::printf("start %s\n", start_name.c_str());
  std::printf("start_s %.6f\n", start_s);
  std::printf("initial_error %.17g\n", initial_error);
  std::printf("optimizer_s %.6f\n", optimizer_s);
  std::printf("iterations %zu\n", optimizer.iterations());
  std::printf("final_error %.17g\n", optimizer.error());
  std::printf("wrote %s\n", output.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s INPUT.g2o OUTPUT.g2o\n", argc > 0 ? argv[0] : "gtsam_driver");
    return 2;
  }
  try {
    return run(argv[1], argv[2]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gtsam_driver: %s\n", e.what());
    return 1;
  }
}
