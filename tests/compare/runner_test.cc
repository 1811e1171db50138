// compare/runner.h end to end: graph files with priors, offsets and 3-D points, read by the
// datasets layer and solved by the filter and the batch solver through run_solver. On a
// tree both are the same linearised propagation, so the filter's marginals must equal the
// batch's (KL ≈ 0); on the simulated 3-D landmark world the optimum scores no worse than
// the filter, both stay consistent with the truth, and noise-free data is solved exactly.
#include "smap/compare/runner.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <string>

#include "smap/compare/metrics.h"
#include "smap/datasets/io.h"
#include "smap/datasets/objective.h"
#include "smap/datasets/simulator.h"

namespace smap::compare {
namespace {

namespace ds = smap::datasets;

std::string numbers(std::initializer_list<double> values) {
  std::string s;
  for (const double v : values) {
    char buffer[40];
    std::snprintf(buffer, sizeof buffer, " %.17g", v);
    s += buffer;
  }
  return s;
}

// Upper triangle of Ω = A Aᵀ + I for a fixed A with entries (r + 2c) mod 5 / 10 − 0.2, so
// that every entry, off-diagonal ones included, weighs the error.
std::string information(int n, double scale) {
  Eigen::MatrixXd A(n, n);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) A(r, c) = ((r + 2 * c) % 5) / 10.0 - 0.2;
  }
  const Eigen::MatrixXd omega = scale * (A * A.transpose() + Eigen::MatrixXd::Identity(n, n));
  std::string s;
  for (int r = 0; r < n; ++r) {
    for (int c = r; c < n; ++c) s += numbers({omega(r, c)});
  }
  return s;
}

std::string quaternion(double angle, const Eigen::Vector3d& axis) {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(angle, axis.normalized()));
  return numbers({q.x(), q.y(), q.z(), q.w()});
}

// A 3-D tree: the root 0 pinned by an EDGE_SE3_PRIOR (through an offset that rotates, so
// its conversion is exercised), the chain 0 → 1 → 2, the branch 1 → 3 → 4, and two points
// each seen once through an offset that rotates and translates. Vertex values are not the
// composition, so the batch solver has to move every node.
std::string tree3d_text() {
  std::string t;
  t += "PARAMS_SE3OFFSET 0 0 0 0" + quaternion(0.4, {1, -2, 0.5}) + "\n";
  t += "PARAMS_SE3OFFSET 1 0.1 -0.2 0.3" + quaternion(-0.7, {0.3, 1, 1}) + "\n";
  t += "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n";
  t += "VERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\n";
  t += "VERTEX_SE3:QUAT 2 2 0 0 0 0 0 1\n";
  t += "VERTEX_TRACKXYZ 10 2 1 0\n";
  t += "VERTEX_SE3:QUAT 3 1 1 0 0 0 0 1\n";
  t += "VERTEX_SE3:QUAT 4 1 2 0 0 0 0 1\n";
  t += "VERTEX_TRACKXYZ 11 0 2 1\n";
  t += "EDGE_SE3_PRIOR 0 0 0.5 -1 2" + quaternion(0.9, {1, 1, 0}) + information(6, 400) + "\n";
  t += "EDGE_SE3:QUAT 0 1 1 0.2 -0.1" + quaternion(0.3, {0, 0, 1}) + information(6, 100) + "\n";
  t += "EDGE_SE3:QUAT 1 2 0.9 -0.3 0.2" + quaternion(0.5, {1, 0, 1}) + information(6, 200) + "\n";
  t += "EDGE_SE3_TRACKXYZ 2 10 1 0.5 1.5 -0.4" + information(3, 50) + "\n";
  t += "EDGE_SE3:QUAT 1 3 0.1 1.1 0.3" + quaternion(-0.6, {0, 1, 0.2}) + information(6, 150) + "\n";
  t += "EDGE_SE3:QUAT 3 4 -0.2 0.8 0.5" + quaternion(1.2, {2, -1, 1}) + information(6, 80) + "\n";
  t += "EDGE_SE3_TRACKXYZ 4 11 1 -0.7 0.9 1.3" + information(3, 30) + "\n";
  return t;
}

// The 2-D counterpart: EDGE_PRIOR_SE2 on the root, EDGE_SE2 chain and branch, EDGE_SE2_XY.
std::string tree2d_text() {
  std::string t;
  t += "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nVERTEX_SE2 2 2 0 0\nVERTEX_XY 10 2 1\n";
  t += "VERTEX_SE2 3 1 1 0\nVERTEX_XY 11 0 2\n";
  t += "EDGE_PRIOR_SE2 0 0.5 -1 0.8" + information(3, 400) + "\n";
  t += "EDGE_SE2 0 1 1 0.2 0.3" + information(3, 100) + "\n";
  t += "EDGE_SE2 1 2 0.9 -0.3 -0.5" + information(3, 200) + "\n";
  t += "EDGE_SE2_XY 2 10 0.5 1.5" + information(2, 50) + "\n";
  t += "EDGE_SE2 1 3 0.1 1.1 1.4" + information(3, 150) + "\n";
  t += "EDGE_SE2_XY 3 11 -0.7 0.9" + information(2, 30) + "\n";
  return t;
}

RunOptions tight_options() {
  RunOptions o;
  o.batch.function_tolerance = 1e-16;
  o.batch.tail_tolerance = 0;
  o.batch.gradient_tolerance = 1e-16;
  o.batch.parameter_tolerance = 1e-16;
  return o;
}

void expect_filter_marginals_equal_the_batch(const ds::Graph& graph) {
  const RunOptions options = tight_options();
  const SolverRun ekf = run_solver(graph, SolverName::kEkf, options);
  const SolverRun batch = run_solver(graph, SolverName::kBatch, options);
  // A tree: every edge is met exactly by both.
  EXPECT_LT(ds::chi2(graph, ekf.estimate), 1e-18);
  EXPECT_LT(ds::chi2(graph, batch.estimate), 1e-18);
  const FilterVsOptimum f = compare_to_optimum(graph, ekf, batch);
  // The prior pins the root: every node has a definite covariance in both runs.
  EXPECT_EQ(f.kl_nodes, graph.num_nodes());
  EXPECT_LT(f.position_max, 1e-9);
  EXPECT_LT(f.kl_max, 1e-9);
  EXPECT_LT(f.kl_reverse_max, 1e-9);
  for (const NodeMetrics& n : f.nodes) {
    EXPECT_LT(n.kl, 1e-9) << "node " << graph.nodes()[n.index].id;
  }
}

TEST(RunSolver, ThreeDimensionalTreeWithAnSe3PriorRootHasTheBatchMarginals) {
  const ds::Graph graph = ds::parse_graph(tree3d_text(), "tree3d.g2o", {});
  ASSERT_EQ(graph.num_nodes(), 7u);
  ASSERT_EQ(graph.num_edges(), 7u);
  expect_filter_marginals_equal_the_batch(graph);
}

TEST(RunSolver, TwoDimensionalTreeWithAnSe2PriorRootHasTheBatchMarginals) {
  const ds::Graph graph = ds::parse_graph(tree2d_text(), "tree2d.g2o", {});
  ASSERT_EQ(graph.num_nodes(), 6u);
  expect_filter_marginals_equal_the_batch(graph);
}

// The 3-D landmark world as a user gets it: written to g2o and read back.
struct World3d {
  ds::Graph graph;
  ds::Graph truth;
};

World3d landmarks3d(int poses, std::uint64_t seed) {
  ds::SimulationOptions o = ds::default_options(ds::World::kLandmarks3d);
  o.poses = poses;
  o.seed = seed;
  const ds::Simulation s = ds::simulate(o);
  return {ds::parse_graph(ds::format_graph(s.graph), "landmarks3d.g2o", {}),
          ds::parse_graph(ds::format_graph(s.truth), "landmarks3d_truth.g2o", {})};
}

TEST(RunSolver, Landmarks3dWorldOptimumBeatsTheFilterAndBothTrackTheTruth) {
  for (const std::uint64_t seed : {1u, 2u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const World3d w = landmarks3d(80, seed);
    const RunOptions options;
    const SolverRun ekf = run_solver(w.graph, SolverName::kEkf, options);
    const SolverRun batch = run_solver(w.graph, SolverName::kBatch, options);
    const double chi2_ekf = ds::chi2(w.graph, ekf.estimate);
    const double chi2_batch = ds::chi2(w.graph, batch.estimate);
    EXPECT_LE(chi2_batch, chi2_ekf * (1.0 + 1e-9));
    EXPECT_LT(chi2_batch, ds::chi2(w.graph));  // the dead-reckoning guess is worse
    for (const SolverRun* run : {&ekf, &batch}) {
      SCOPED_TRACE(run->name);
      const VsTruth t = compare_to_truth(w.graph, *run, w.truth.values());
      ASSERT_TRUE(std::isfinite(t.ate_rmse));
      EXPECT_GT(t.ate_rmse, 0.0);
      // Small in the run's own units: the squared position error averages to about the
      // trace of its position covariance when the run is consistent; allow a factor 4.
      double trace = 0.0;
      std::size_t poses = 0;
      for (std::size_t i = 0; i < w.graph.num_nodes(); ++i) {
        if (w.graph.nodes()[i].kind != ds::NodeKind::kPose3) continue;
        trace += run->covariance(i)->topLeftCorner<3, 3>().trace();
        ++poses;
      }
      EXPECT_EQ(t.poses, poses);
      EXPECT_LT(t.ate_rmse * t.ate_rmse, 4.0 * trace / static_cast<double>(poses));
      EXPECT_TRUE(std::isfinite(t.landmark_rmse));
      EXPECT_GT(t.landmarks, 10u);
    }
  }
}

TEST(RunSolver, NoiseFreeLandmarks3dWorldIsSolvedExactly) {
  // The truth graph: noise-free measurements whose composition is the truth. The filter's
  // innovations are zero and the batch starts at its optimum: both return the truth.
  const World3d w = landmarks3d(60, 3);
  const ds::Estimate truth = w.truth.values();
  for (const SolverName s : {SolverName::kEkf, SolverName::kIekf, SolverName::kBatch}) {
    SCOPED_TRACE(to_string(s));
    const SolverRun run = run_solver(w.truth, s, RunOptions{});
    EXPECT_LT(ds::chi2(w.truth, run.estimate), 1e-18);
    double worst = 0.0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      worst = std::max(worst, node_difference(w.truth.nodes()[i].kind, run.estimate[i], truth[i])
                                  .lpNorm<Eigen::Infinity>());
    }
    EXPECT_LT(worst, 1e-9);
  }
}

}  // namespace
}  // namespace smap::compare
