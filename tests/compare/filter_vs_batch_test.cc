// Every edge kind of the Graph through every solver (ekf, iekf, fej, batch) on small graphs
// built in code whose answer is known without either solver:
//  * consistent graphs: the measurements are the exact relations of a random truth, so
//    every residual vanishes at the truth, the batch optimum is the truth and no filter
//    update moves off it. The filter's covariance is then the information of the same
//    Jacobians at the same point, accumulated in another order, so it equals the batch
//    marginals (KL ≈ 0). Trees (each rooted by a prior or a held pose) are the case the
//    filter builds by compounding alone (Case I-a/I-b, §4.2), the mean being the
//    composition of the measurements; the loops add Case II updates [paper eq. 16].
//  * a single node with a prior: the covariance is the Laplace marginal (JᵀΩJ)⁻¹ of the
//    prior's error, J taken here by central differences of that error written out;
//  * linear-Gaussian graphs with noisy measurements (point priors, points seen from a
//    held pose): the Kalman filter is exact, so filter = batch.
// Also the filters on public datasets, bounded by the batch optimum (skipped when absent).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "smap/compare/metrics.h"
#include "smap/compare/runner.h"
#include "smap/datasets/graph.h"
#include "smap/datasets/io.h"
#include "smap/datasets/objective.h"

namespace smap::compare {
namespace {

namespace ds = datasets;
using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Quaterniond;
using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::VectorXd;
using Vec7 = Eigen::Matrix<double, 7, 1>;

constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------------------------------
// Graphs built in code, with their truth

struct Case {
  std::string name;
  ds::Graph graph;
  ds::Estimate truth;         ///< aligned with graph.nodes()
  bool consistent = true;     ///< measurements are the truth's exact relations
  std::vector<bool> is_root;  ///< held nodes (zero covariance in both solvers)
};

class Builder {
 public:
  explicit Builder(std::string name, std::uint64_t seed) : rng_(seed) { c_.name = std::move(name); }

  double uniform(double lo, double hi) { return std::uniform_real_distribution<>(lo, hi)(rng_); }
  double normal(double sigma) { return std::normal_distribution<>(0.0, sigma)(rng_); }
  Quaterniond quaternion() {
    Quaterniond q(normal(1), normal(1), normal(1), normal(1));
    return q.normalized();
  }

  // A node at its true value, its initial estimate perturbed (the batch has to iterate).
  void pose2(ds::NodeId id, double x, double y, double phi, bool held = false) {
    ds::NodeValue truth(3);
    truth << x, y, phi;
    ds::NodeValue start = truth;
    if (!held) start += Vector3d(normal(0.05), normal(0.05), normal(0.02));
    add(id, ds::NodeKind::kPose2, truth, start, held);
  }
  void point2(ds::NodeId id, double x, double y) {
    ds::NodeValue truth(2);
    truth << x, y;
    add(id, ds::NodeKind::kPoint2, truth,
        truth + ds::NodeValue(Vector2d(normal(0.05), normal(0.05))), false);
  }
  void pose3(ds::NodeId id, const Vector3d& t, const Quaterniond& q, bool held = false) {
    const ds::NodeValue truth = value3(t, q);
    const Quaterniond dq(1.0, normal(0.01), normal(0.01), normal(0.01));
    const ds::NodeValue start =
        held ? truth
             : value3(t + Vector3d(normal(0.05), normal(0.05), normal(0.05)), q * dq.normalized());
    add(id, ds::NodeKind::kPose3, truth, start, held);
  }
  void point3(ds::NodeId id, const Vector3d& p) {
    add(id, ds::NodeKind::kPoint3, p, p + Vector3d(normal(0.05), normal(0.05), normal(0.05)),
        false);
  }

  // Random symmetric positive-definite information, correlated, condition number ≲ 100.
  MatrixXd information(int n, double scale) {
    MatrixXd A(n, n);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) A(i, j) = normal(1.0);
    }
    return scale * (A.transpose() * A / n + 0.2 * MatrixXd::Identity(n, n));
  }

  // g2o EDGE_SE2 / EDGE_SE3:QUAT between i and j: z = ⊖x_i ⊕ x_j written out.
  void relative(ds::NodeId i, ds::NodeId j) {
    const ds::NodeValue& a = truth(i);
    const ds::NodeValue& b = truth(j);
    if (a.size() == 3) {
      const Eigen::Rotation2Dd R(a(2));
      const Vector2d t = R.inverse() * (b.head<2>() - a.head<2>());
      edge(ds::EdgeKind::kRelativePose2, {i, j}, Vector3d(t(0), t(1), wrap(b(2) - a(2))),
           information(3, 100.0));
    } else {
      const Quaterniond qa = quat(a);
      const Vector3d t = qa.conjugate() * (b.head<3>() - a.head<3>());
      edge(ds::EdgeKind::kRelativePose3, {i, j}, value3(t, qa.conjugate() * quat(b)),
           information(6, 100.0));
    }
  }
  // EDGE_SE2_XY / EDGE_SE3_TRACKXYZ: the point in the pose's frame, R_iᵀ(l − t_i) [+ noise].
  void observe(ds::NodeId pose, ds::NodeId point, double sigma = 0.0) {
    const ds::NodeValue& x = truth(pose);
    const ds::NodeValue& l = truth(point);
    if (x.size() == 3) {
      const Vector2d z = Eigen::Rotation2Dd(x(2)).inverse() * (l.head<2>() - x.head<2>());
      edge(ds::EdgeKind::kPosePoint2, {pose, point}, z + Vector2d(normal(sigma), normal(sigma)),
           information(2, 50.0));
    } else {
      const Vector3d z = quat(x).conjugate() * (l.head<3>() - x.head<3>());
      edge(ds::EdgeKind::kPosePoint3, {pose, point},
           z + Vector3d(normal(sigma), normal(sigma), normal(sigma)), information(3, 50.0));
    }
  }
  // A prior at the true value (pose2, pose3, point2, point3) [+ noise on a point].
  void prior(ds::NodeId id, double sigma = 0.0, double scale = 200.0) {
    ds::NodeValue z = truth(id);
    if (!ds::is_pose(c_.graph.node(id).kind)) {
      for (Eigen::Index k = 0; k < z.size(); ++k) z(k) += normal(sigma);
    }
    edge(ds::EdgeKind::kPrior, {id}, z,
         information(ds::tangent_size(c_.graph.node(id).kind), scale));
  }
  // The paper's rectangle [§5] on four point2 nodes, loose (C(v) = σ² I).
  void rectangle(ds::NodeId i, ds::NodeId j, ds::NodeId k, ds::NodeId l, double sigma) {
    ds::Edge e;
    e.kind = ds::EdgeKind::kShape;
    e.shape = ds::ShapeKind::kRectangle;
    e.nodes = {i, j, k, l};
    e.z = Vector3d::Zero();
    e.information = Matrix3d::Identity() / (sigma * sigma);
    c_.graph.add_edge(e);
  }

  void inconsistent() { c_.consistent = false; }
  Case build() {
    c_.graph.set_values(start_);
    return std::move(c_);
  }

  static ds::NodeValue value3(const Vector3d& t, const Quaterniond& q) {
    ds::NodeValue v(7);
    v << t, q.x(), q.y(), q.z(), q.w();
    return v;
  }
  static Quaterniond quat(const ds::NodeValue& v) { return Quaterniond(v(6), v(3), v(4), v(5)); }
  static double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

 private:
  const ds::NodeValue& truth(ds::NodeId id) const { return c_.truth[c_.graph.index_of(id)]; }
  void add(ds::NodeId id, ds::NodeKind kind, const ds::NodeValue& truth, const ds::NodeValue& start,
           bool held) {
    ds::Node n;
    n.id = id;
    n.kind = kind;
    n.value = truth;
    n.fixed = held;
    c_.graph.add_node(n);
    c_.truth.push_back(truth);
    start_.push_back(start);
    c_.is_root.push_back(held);
  }
  void edge(ds::EdgeKind kind, std::vector<ds::NodeId> nodes, const ds::NodeValue& z,
            const MatrixXd& omega) {
    ds::Edge e;
    e.kind = kind;
    e.nodes = std::move(nodes);
    e.z = z;
    e.information = omega;
    c_.graph.add_edge(e);
  }

  std::mt19937_64 rng_;
  Case c_;
  ds::Estimate start_;
};

// 2-D tree rooted by a pose prior: a chain, a branch, an edge read backwards (j → i, the
// driver's from_second relation) and landmarks, each seen once.
Case tree2_pose_prior() {
  Builder b("tree2-pose-prior", 21);
  b.pose2(0, 1.0, -2.0, 0.7);
  b.pose2(1, 3.0, -1.5, 1.9);
  b.pose2(2, 2.0, 1.0, -2.8);
  b.pose2(3, 5.0, 0.5, 3.1);
  b.point2(10, 4.0, 4.0);
  b.point2(11, -1.0, 2.0);
  b.prior(0);
  b.relative(0, 1);
  b.relative(2, 1);  // creates pose 2 from pose 1 through the reversed relation
  b.relative(1, 3);
  b.observe(2, 10);
  b.observe(3, 11);
  return b.build();
}

// The same shape in 3-D, rooted by a pose3 prior (the Case I-a root of EDGE_SE3_PRIOR).
Case tree3_pose_prior() {
  Builder b("tree3-pose-prior", 31);
  b.pose3(0, Vector3d(1, -2, 0.5), b.quaternion());
  b.pose3(1, Vector3d(3, -1, 1.0), b.quaternion());
  b.pose3(2, Vector3d(2, 1, -1.0), b.quaternion());
  b.pose3(3, Vector3d(5, 0, 2.0), b.quaternion());
  b.point3(10, Vector3d(4, 4, 1));
  b.point3(11, Vector3d(-1, 2, 0));
  b.prior(0);
  b.relative(0, 1);
  b.relative(2, 1);
  b.relative(1, 3);
  b.observe(2, 10);
  b.observe(3, 11);
  return b.build();
}

// Trees rooted by a held pose (g2o FIX; the filter's world frame of §5).
Case tree2_held_root() {
  Builder b("tree2-held-root", 22);
  b.pose2(0, 0.5, 0.5, -0.4, true);
  b.pose2(1, 2.0, 0.0, 2.5);
  b.pose2(2, 1.0, 3.0, -1.0);
  b.point2(10, 3.0, 3.0);
  b.relative(0, 1);
  b.relative(1, 2);
  b.observe(1, 10);
  return b.build();
}

Case tree3_held_root() {
  Builder b("tree3-held-root", 32);
  b.pose3(0, Vector3d(0.5, 0.5, 0), b.quaternion(), true);
  b.pose3(1, Vector3d(2, 0, 1), b.quaternion());
  b.pose3(2, Vector3d(1, 3, -1), b.quaternion());
  b.point3(10, Vector3d(3, 3, 3));
  b.relative(0, 1);
  b.relative(2, 1);
  b.observe(2, 10);
  return b.build();
}

// Consistent graphs with loops: every edge kind as a Case II update.
Case loop2() {
  Builder b("loop2-all-kinds", 23);
  b.pose2(0, 0.0, 0.0, 0.3);
  b.pose2(1, 2.0, 0.5, 1.6);
  b.pose2(2, 1.5, 2.5, 3.0);
  b.pose2(3, -0.5, 1.5, -2.0);
  b.point2(10, 1.0, 1.0);
  b.point2(11, 3.0, 3.0);
  b.prior(0);
  b.relative(0, 1);
  b.relative(1, 2);
  b.relative(2, 3);
  b.relative(3, 0);  // loop closure
  b.observe(0, 10);
  b.observe(2, 10);
  b.observe(1, 11);
  b.observe(3, 11);
  b.prior(2);   // a pose2 prior as a Case II update
  b.prior(11);  // a point2 prior as a Case II update
  return b.build();
}

Case loop3() {
  Builder b("loop3-all-kinds", 33);
  b.pose3(0, Vector3d(0, 0, 0), b.quaternion());
  b.pose3(1, Vector3d(2, 0.5, 1), b.quaternion());
  b.pose3(2, Vector3d(1.5, 2.5, -1), b.quaternion());
  b.pose3(3, Vector3d(-0.5, 1.5, 0.5), b.quaternion());
  b.point3(10, Vector3d(1, 1, 1));
  b.point3(11, Vector3d(3, 3, -2));
  b.prior(0);
  b.relative(0, 1);
  b.relative(1, 2);
  b.relative(2, 3);
  b.relative(3, 0);
  b.observe(0, 10);
  b.observe(2, 10);
  b.observe(1, 11);
  b.observe(3, 11);
  b.prior(2);
  b.prior(11);
  return b.build();
}

// The shape constraint: four point2 roots with priors at a true rectangle's corners and the
// loose rectangle on them.
Case rectangle_loose() {
  Builder b("rectangle-loose", 24);
  const Vector2d j(1.0, 2.0);
  const Vector2d u = 3.0 * Vector2d(std::cos(0.4), std::sin(0.4));
  const Vector2d v = 1.5 * Vector2d(-std::sin(0.4), std::cos(0.4));
  b.point2(1, (j + u)(0), (j + u)(1));
  b.point2(2, j(0), j(1));
  b.point2(3, (j + v)(0), (j + v)(1));
  b.point2(4, (j + u + v)(0), (j + u + v)(1));
  for (ds::NodeId p = 1; p <= 4; ++p) b.prior(p, 0.0, 20.0);
  b.rectangle(1, 2, 3, 4, 0.05);
  return b.build();
}

// Linear-Gaussian graphs with noisy measurements: a point root with its prior (Case I-a),
// points created from a held pose and seen again, noisy point priors as Case II.
Case linear2() {
  Builder b("linear2", 25);
  b.point2(10, 2.0, 1.0);
  b.pose2(0, 0.0, 0.0, 0.8, true);
  b.point2(11, -1.0, 3.0);
  b.point2(12, 4.0, -2.0);
  b.prior(10, 0.1, 50.0);
  b.observe(0, 10, 0.1);
  b.observe(0, 11, 0.1);
  b.observe(0, 11, 0.1);
  b.observe(0, 12, 0.1);
  b.prior(12, 0.1, 30.0);
  b.prior(11, 0.1, 10.0);
  b.inconsistent();
  return b.build();
}

Case linear3() {
  Builder b("linear3", 35);
  b.point3(10, Vector3d(2, 1, 0.5));
  b.pose3(0, Vector3d(0, 0, 1), b.quaternion(), true);
  b.point3(11, Vector3d(-1, 3, 2));
  b.point3(12, Vector3d(4, -2, -1));
  b.prior(10, 0.1, 50.0);
  b.observe(0, 10, 0.1);
  b.observe(0, 11, 0.1);
  b.observe(0, 11, 0.1);
  b.observe(0, 12, 0.1);
  b.prior(12, 0.1, 30.0);
  b.prior(11, 0.1, 10.0);
  b.inconsistent();
  return b.build();
}

std::vector<std::function<Case()>> all_cases() {
  return {tree2_pose_prior, tree3_pose_prior, tree2_held_root, tree3_held_root, loop2, loop3,
          rectangle_loose,  linear2,          linear3};
}

// ---------------------------------------------------------------------------------------
// Every case × every filter, against the batch on the same graph

RunOptions exact_options() {
  RunOptions options;
  // Gauss–Newton: LM's damping would stop the batch ~1e-9 short of a linear optimum.
  options.batch.algorithm = batch_ls::Algorithm::kGaussNewton;
  options.batch.function_tolerance = 1e-16;
  options.batch.tail_tolerance = 0;
  options.batch.gradient_tolerance = 1e-16;
  options.batch.parameter_tolerance = 1e-16;
  options.batch.max_iterations = 100;
  options.filter.iekf_tolerance = 1e-14;
  return options;
}

double max_relative(const Covariance& a, const Covariance& b) {
  const double scale = std::max(b.cwiseAbs().maxCoeff(), 1e-300);
  return (a - b).cwiseAbs().maxCoeff() / scale;
}

class EveryEdgeKind : public ::testing::TestWithParam<std::tuple<int, SolverName>> {};

TEST_P(EveryEdgeKind, FilterEqualsTheBatchOptimumWhereTheAnswerIsKnown) {
  const Case c = all_cases()[static_cast<std::size_t>(std::get<0>(GetParam()))]();
  const SolverName solver = std::get<1>(GetParam());
  SCOPED_TRACE(c.name + " " + to_string(solver));
  const RunOptions options = exact_options();
  const SolverRun batch = run_solver(c.graph, SolverName::kBatch, options);
  const SolverRun filter = run_solver(c.graph, solver, options);
  const std::size_t n = c.graph.num_nodes();
  ASSERT_EQ(filter.estimate.size(), n);

  for (std::size_t i = 0; i < n; ++i) {
    const ds::NodeKind kind = c.graph.nodes()[i].kind;
    const double to_batch = node_difference(kind, filter.estimate[i], batch.estimate[i]).norm();
    EXPECT_LT(to_batch, 1e-9) << "node " << c.graph.nodes()[i].id;
    if (c.consistent) {
      // The truth is the composition of the measurements (a tree) and the optimum (any
      // consistent graph): both solvers must land on it.
      EXPECT_LT(node_difference(kind, filter.estimate[i], c.truth[i]).norm(), 1e-9)
          << "filter, node " << c.graph.nodes()[i].id;
      EXPECT_LT(node_difference(kind, batch.estimate[i], c.truth[i]).norm(), 1e-9)
          << "batch, node " << c.graph.nodes()[i].id;
    }
    const Covariance* cf = filter.covariance(i);
    const Covariance* cb = batch.covariance(i);
    ASSERT_NE(cf, nullptr);
    ASSERT_NE(cb, nullptr);
    if (c.is_root[i]) {
      EXPECT_EQ(cf->cwiseAbs().maxCoeff(), 0.0) << "held node " << c.graph.nodes()[i].id;
      EXPECT_EQ(cb->cwiseAbs().maxCoeff(), 0.0) << "held node " << c.graph.nodes()[i].id;
    } else {
      EXPECT_LT(max_relative(*cf, *cb), 1e-9) << "node " << c.graph.nodes()[i].id << "\nfilter\n"
                                              << *cf << "\nbatch\n"
                                              << *cb;
    }
  }
  const FilterVsOptimum f = compare_to_optimum(c.graph, filter, batch);
  std::size_t free_nodes = 0;
  for (const bool root : c.is_root) free_nodes += root ? 0 : 1;
  EXPECT_EQ(f.kl_nodes, free_nodes);
  EXPECT_LT(f.kl_max, 1e-9);
  EXPECT_LT(f.kl_reverse_max, 1e-9);
}

std::string case_name(const ::testing::TestParamInfo<EveryEdgeKind::ParamType>& info) {
  std::string name = all_cases()[static_cast<std::size_t>(std::get<0>(info.param))]().name + "_" +
                     to_string(std::get<1>(info.param));
  for (char& ch : name) {
    if (ch == '-') ch = '_';
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(SmallGraphs, EveryEdgeKind,
                         ::testing::Combine(::testing::Range(0, 9),
                                            ::testing::Values(SolverName::kEkf, SolverName::kIekf,
                                                              SolverName::kFej)),
                         case_name);

TEST(EveryEdgeKindCases, CoverEveryEdgeAndNodeKind) {
  // The family above must reach every kind the Graph has: a kind added to the Graph
  // without a case here fails this test.
  std::vector<bool> edges(6, false);
  std::vector<bool> priors(4, false);
  for (const auto& make : all_cases()) {
    const Case c = make();
    for (const ds::Edge& e : c.graph.edges()) {
      edges[static_cast<std::size_t>(e.kind)] = true;
      if (e.kind == ds::EdgeKind::kPrior) {
        priors[static_cast<std::size_t>(c.graph.node(e.nodes[0]).kind)] = true;
      }
    }
  }
  for (std::size_t k = 0; k < edges.size(); ++k) EXPECT_TRUE(edges[k]) << "edge kind " << k;
  for (std::size_t k = 0; k < priors.size(); ++k) EXPECT_TRUE(priors[k]) << "prior on kind " << k;
}

// ---------------------------------------------------------------------------------------
// A single node with a prior: the covariance is the prior's Laplace marginal (JᵀΩJ)⁻¹

// The prior's error r(z ⊞ δ) written out with Eigen (not geometry/): 2-D
// [R(z_φ)ᵀ(t − t_z); wrap(φ − z_φ)], 3-D [R_zᵀ(t − t_z); vec(q_z⁻¹ q)], points p − z.
VectorXd prior_error_at(ds::NodeKind kind, const ds::NodeValue& z, const VectorXd& d) {
  switch (kind) {
    case ds::NodeKind::kPose2: {
      const Vector2d t = Eigen::Rotation2Dd(z(2)).inverse() * d.head<2>();
      return Vector3d(t(0), t(1), Builder::wrap(d(2)));
    }
    case ds::NodeKind::kPose3: {
      const Quaterniond qz = Builder::quat(z);
      const Vector3d w = d.tail<3>();
      const Quaterniond exp_w = w.norm() > 0.0
                                    ? Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized()))
                                    : Quaterniond::Identity();
      const Quaterniond q = qz * exp_w;
      const Quaterniond e = qz.conjugate() * q;
      VectorXd r(6);
      r << qz.conjugate() * d.head<3>(), (e.w() < 0 ? -1.0 : 1.0) * e.vec();
      return r;
    }
    default:
      return d;
  }
}

MatrixXd laplace_marginal(ds::NodeKind kind, const ds::NodeValue& z, const MatrixXd& omega) {
  const int k = ds::tangent_size(kind);
  MatrixXd J(k, k);
  const double h = 1e-6;
  for (int c = 0; c < k; ++c) {
    VectorXd dp = VectorXd::Zero(k);
    VectorXd dm = VectorXd::Zero(k);
    dp(c) = h;
    dm(c) = -h;
    J.col(c) = (prior_error_at(kind, z, dp) - prior_error_at(kind, z, dm)) / (2 * h);
  }
  return (J.transpose() * omega * J).inverse();
}

class SinglePrior : public ::testing::TestWithParam<std::tuple<ds::NodeKind, SolverName>> {};

TEST_P(SinglePrior, CovarianceIsTheLaplaceMarginalOfThePrior) {
  const ds::NodeKind kind = std::get<0>(GetParam());
  const SolverName solver = std::get<1>(GetParam());
  Builder b("single-prior", 40 + static_cast<int>(kind));
  if (kind == ds::NodeKind::kPose2) b.pose2(7, 3.0, -1.0, 2.6);
  if (kind == ds::NodeKind::kPoint2) b.point2(7, 3.0, -1.0);
  if (kind == ds::NodeKind::kPose3) b.pose3(7, Vector3d(3, -1, 2), b.quaternion());
  if (kind == ds::NodeKind::kPoint3) b.point3(7, Vector3d(3, -1, 2));
  b.prior(7);
  const Case c = b.build();
  const ds::Edge& prior = c.graph.edges()[0];
  const MatrixXd expected = laplace_marginal(kind, prior.z, MatrixXd(prior.information));
  const SolverRun run = run_solver(c.graph, solver, exact_options());
  ASSERT_NE(run.covariance(0), nullptr);
  const MatrixXd got = *run.covariance(0);
  EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 1e-8 * expected.cwiseAbs().maxCoeff())
      << ds::to_string(kind) << " " << to_string(solver) << "\ngot\n"
      << got << "\nexpected\n"
      << expected;
  EXPECT_LT(node_difference(kind, run.estimate[0], prior.z).norm(), 1e-9);
}

INSTANTIATE_TEST_SUITE_P(
    EveryKind, SinglePrior,
    ::testing::Combine(::testing::Values(ds::NodeKind::kPose2, ds::NodeKind::kPoint2,
                                         ds::NodeKind::kPose3, ds::NodeKind::kPoint3),
                       ::testing::Values(SolverName::kEkf, SolverName::kIekf, SolverName::kFej,
                                         SolverName::kBatch)));

// ---------------------------------------------------------------------------------------
// Public datasets (skipped when absent): the filters' objective lies between the batch
// optimum and a bound above it

RunOptions no_covariances() {
  RunOptions options;
  options.covariances = false;
  return options;
}

// The best optimum found: the lowest chi² of the batch started from the file's values,
// from the composed odometry and from the iterated EKF's estimate. On MIT Killian Court
// the first two reach only a local minimum (chi² 770.7) that the iterated EKF's estimate
// beats (363.8); the batch from that estimate reaches 41.2. The batch from the file alone
// is no lower bound there. `from_iekf`
// false: the first two only (a full-mode filter on a large graph costs minutes).
double best_optimum(const ds::Graph& graph, const std::string& name, bool from_iekf = true) {
  RunExtras iekf;
  std::vector<batch_ls::InitialGuess> starts = {batch_ls::InitialGuess::kFile,
                                                batch_ls::InitialGuess::kOdometry};
  if (from_iekf) {
    run_solver(graph, SolverName::kIekf, no_covariances(), &iekf);
    starts.push_back(batch_ls::InitialGuess::kGiven);
  }
  double best = std::numeric_limits<double>::infinity();
  for (const batch_ls::InitialGuess start : starts) {
    RunOptions options = no_covariances();
    options.batch.initial_guess = start;
    options.batch.initial_estimate = iekf.filter.estimate;
    RunExtras extras;
    run_solver(graph, SolverName::kBatch, options, &extras);
    std::cout << name << " batch from "
              << (start == batch_ls::InitialGuess::kGiven ? "the iekf estimate"
                                                          : batch_ls::to_string(start))
              << ": chi2 " << extras.batch.final_chi2 << "\n";
    best = std::min(best, extras.batch.final_chi2);
  }
  return best;
}

std::string dataset(const std::string& name) {
  const std::string path = std::string(SMAP_DATA_DIR) + "/" + name;
  return std::ifstream(path).good() ? path : std::string();
}

// The filters' chi² at the end of a run: never below the best optimum of the same graph
// (up to the optimum's own convergence, 1e-6 relative), and at most twice the ratio to it
// measured on 2026-12-17 for each filter (the test prints the ratios): a filter that gets
// worse fails. Measured: MITb ekf 6.3e6, iekf 8.8, fej 5.4e6 (the plain EKF and FEJ diverge
// on its loop closures); tinyGrid3D 5.8, 3.2, 6.2; smallGrid3D 1.60, 1.17, 3.41.
TEST(DriverOnDatasets, PoseGraphsEndBelowTheirInitialObjective) {
  struct Bound {
    const char* name;
    double ekf;  ///< largest chi²(filter) / chi²(optimum) allowed, per filter
    double iekf;
    double fej;
    double of(SolverName solver) const {
      return solver == SolverName::kEkf ? ekf : solver == SolverName::kIekf ? iekf : fej;
    }
  };
  int ran = 0;
  for (const Bound& bound :
       {Bound{"2d/input_MITb_g2o.g2o", 1.3e7, 18.0, 1.1e7},
        Bound{"3d/tinyGrid3D.g2o", 12.0, 6.5, 12.5}, Bound{"3d/smallGrid3D.g2o", 3.2, 2.4, 7.0}}) {
    const std::string path = dataset(bound.name);
    if (path.empty()) continue;
    const ds::Graph graph = ds::read_graph(path);
    const double initial = ds::chi2(graph);
    const double optimum = best_optimum(graph, bound.name);
    for (const SolverName solver : {SolverName::kEkf, SolverName::kIekf, SolverName::kFej}) {
      RunExtras extras;
      const SolverRun run = run_solver(graph, solver, no_covariances(), &extras);
      const stochastic_map::DriverResult& result = extras.filter;
      const double chi2 = ds::chi2(graph, run.estimate);
      std::cout << bound.name << " " << to_string(solver) << ": chi2 " << chi2 << " (initial "
                << initial << ", batch optimum " << optimum << ", ratio " << chi2 / optimum << "), "
                << result.accepted << " updates, " << result.seconds << " s\n";
      EXPECT_LT(chi2, initial) << bound.name << " " << to_string(solver);
      EXPECT_GE(chi2, optimum * (1.0 - 1e-6)) << bound.name << " " << to_string(solver);
      EXPECT_LE(chi2, bound.of(solver) * optimum) << bound.name << " " << to_string(solver);
      EXPECT_EQ(result.accepted + result.rejected + (graph.num_nodes() - result.roots),
                graph.num_edges())
          << bound.name;
      EXPECT_EQ(result.state_size,
                stochastic_map::state_dimension(graph, stochastic_map::Mode::kFull));
    }
    ++ran;
  }
  if (ran == 0) GTEST_SKIP() << "no pose-graph dataset in " << SMAP_DATA_DIR;
}

TEST(DriverOnDatasets, VictoriaParkInSlamMode) {
  const std::string path = dataset("landmark/victoria_park.g2o");
  if (path.empty()) GTEST_SKIP() << "landmark/victoria_park.g2o not in " << SMAP_DATA_DIR;
  const ds::Graph graph = ds::read_graph(path);
  RunOptions options = no_covariances();
  options.filter.mode = stochastic_map::Mode::kSlam;
  RunExtras extras;
  const SolverRun run = run_solver(graph, SolverName::kEkf, options, &extras);
  const stochastic_map::DriverResult& result = extras.filter;
  std::size_t points = 0;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < graph.num_nodes(); ++i) {
    points += graph.nodes()[i].kind == ds::NodeKind::kPoint2;
    kept += result.kept[i];
  }
  EXPECT_EQ(kept, points + 1);
  EXPECT_EQ(result.state_size, 3 + 2 * points);
  EXPECT_EQ(result.skipped, 0u);  // every edge involves the current pose
  // The trajectory the filter passed through (each pose as it was when the robot left it)
  // and its final landmarks, scored on the whole graph against the batch optimum.
  const double chi2 = ds::chi2(graph, result.estimate);
  const double optimum = best_optimum(graph, "victoria_park", false);
  std::cout << "victoria_park slam ekf: chi2 of the filtered trajectory " << chi2
            << " (dead reckoning " << ds::chi2(graph) << ", batch optimum " << optimum << ", ratio "
            << chi2 / optimum << "), " << result.accepted << " updates, " << result.seconds
            << " s\n";
  EXPECT_LT(chi2, ds::chi2(graph));
  EXPECT_GE(chi2, optimum * (1.0 - 1e-6));
  // Measured 79.5 against the optimum from the file's values with the line search (chi²
  // 250 071); 39.5 against the 503 458 at which the solve without it stops.
  EXPECT_LE(chi2, 160.0 * optimum);
}

}  // namespace
}  // namespace smap::compare
