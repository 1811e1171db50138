#include "smap/batch_ls/initialization.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <random>
#include <string>

#include "smap/batch_ls/solve.h"
#include "smap/datasets/objective.h"
#include "smap/geometry/angle.h"
#include "smap/geometry/pose2.h"
#include "smap/geometry/pose3.h"
#include "test_graphs.h"

namespace smap::batch_ls {
namespace {

namespace g = smap::geometry;
using datasets::Graph;
constexpr double kPi = g::kPi<double>;

// Distance between two estimates, headings compared on the circle.
double max_difference(const Graph& graph, const datasets::Estimate& a,
                      const datasets::Estimate& b) {
  double d = 0;
  for (std::size_t i = 0; i < graph.num_nodes(); ++i) {
    datasets::NodeValue diff = a[i] - b[i];
    if (graph.nodes()[i].kind == datasets::NodeKind::kPose2) diff(2) = g::wrap_angle(diff(2));
    d = std::max(d, diff.cwiseAbs().maxCoeff());
  }
  return d;
}

TEST(OdometryGuess, ZeroesEveryCreatorEdgeAndKeepsTheRoot) {
  testing::Simulation s;
  s.landmarks = 6;
  s.start_noise = 0.5;
  const testing::SimulatedGraph sim = testing::simulate(s);
  const Graph& graph = sim.graph;
  const datasets::Estimate x = odometry_guess(graph);
  const datasets::Arrival arrival = graph.arrival();
  std::size_t creators = 0;
  for (std::size_t e = 0; e < graph.num_edges(); ++e) {
    if (!arrival.is_creator[e]) continue;
    ++creators;
    EXPECT_LT(datasets::edge_chi2(graph, x, e), 1e-20) << "creator edge " << e;
  }
  EXPECT_EQ(creators, graph.num_nodes() - 1);
  EXPECT_EQ(x[0], graph.nodes()[0].value);
}

TEST(OdometryGuess, ComposesTheChainEvenWhenAnEdgePointsBackwards) {
  // x_k = x_{k−1} ⊕ z_k, [paper §3.2.1]; the edge 2→3 is stored as 3→2 with ⊖z.
  const g::Pose2d start(1.0, 2.0, 3.0);
  const g::Pose2d steps[3] = {{1.0, 0.0, 0.5}, {0.5, 0.5, 3.0}, {2.0, -1.0, -1.0}};
  Graph graph;
  for (int i = 0; i < 4; ++i) {
    datasets::Node n;
    n.id = 10 * i;
    n.value = i == 0 ? start : g::Pose2d(0, 0, 0);
    graph.add_node(n);
  }
  for (int k = 0; k < 3; ++k) {
    datasets::Edge e;
    const bool backwards = k == 2;
    e.nodes = backwards ? std::vector<datasets::NodeId>{30, 20}
                        : std::vector<datasets::NodeId>{10 * k, 10 * (k + 1)};
    e.z = backwards ? g::inverse(steps[k]) : steps[k];
    e.information = Eigen::Matrix3d::Identity();
    graph.add_edge(e);
  }
  const datasets::Estimate x = odometry_guess(graph);
  g::Pose2d expected = start;
  for (int k = 0; k < 3; ++k) {
    expected = g::compose(expected, steps[k]);
    const g::Pose2d got = x[static_cast<std::size_t>(k + 1)];
    EXPECT_LT((got.head<2>() - expected.head<2>()).norm(), 1e-12) << "pose " << k + 1;
    EXPECT_NEAR(g::wrap_angle(got(2) - expected(2)), 0.0, 1e-12);
  }
}

// A 2-D start on noise-free graphs whose stored values are far from the truth, headings
// included: the anchor (pose 0) carries the true value, so the whole graph is recovered.
void expect_recovers_noise_free_graphs(datasets::Estimate (*guess)(const Graph&)) {
  testing::Simulation s;
  s.poses = 40;
  s.loops = 15;
  s.landmarks = 6;
  s.noise = 0.0;
  s.start_noise = 1.0;
  for (const unsigned seed : {1u, 2u, 3u}) {
    s.seed = seed;
    const testing::SimulatedGraph sim = testing::simulate(s);
    ASSERT_GT(datasets::chi2(sim.graph), 1e3);
    const datasets::Estimate x = guess(sim.graph);
    EXPECT_LT(max_difference(sim.graph, x, sim.truth), 1e-9) << "seed " << seed;
    EXPECT_LT(datasets::chi2(sim.graph, x), 1e-12);
  }
}

TEST(RotationFirstGuess, RecoversANoiseFreeGraphFromAPoorStart) {
  expect_recovers_noise_free_graphs(&rotation_first_guess);
}

TEST(RotationFirstGuess, SpreadsAHeadingMisclosureEvenlyAroundALoop) {
  // Four poses in a loop, each edge turning by π/2 + δ_k: the measured turns add up to
  // 2π + Σδ, so the closing edge is unwrapped by 2π, and with equal weights the linear
  // least-squares headings leave each edge the same residual −Σδ/4.
  const double delta[4] = {0.02, -0.01, 0.05, 0.03};
  const double misclosure = delta[0] + delta[1] + delta[2] + delta[3];
  Graph graph;
  for (int i = 0; i < 4; ++i) {
    datasets::Node n;
    n.id = i;
    n.value = g::Pose2d(0, 0, 0);
    graph.add_node(n);
  }
  for (int k = 0; k < 4; ++k) {
    datasets::Edge e;
    e.nodes = {k, (k + 1) % 4};
    e.z = g::Pose2d(1.0, 0.0, kPi / 2 + delta[k]);
    e.information = Eigen::Matrix3d::Identity();
    graph.add_edge(e);
  }
  const datasets::Estimate x = rotation_first_guess(graph);
  for (int k = 0; k < 4; ++k) {
    const double turn =
        x[static_cast<std::size_t>((k + 1) % 4)](2) - x[static_cast<std::size_t>(k)](2);
    EXPECT_NEAR(g::wrap_angle(turn - (kPi / 2 + delta[k])), -misclosure / 4, 1e-12) << "edge " << k;
  }
}

TEST(RotationFirstGuess, PositionsAreTheExactMinimumGivenTheHeadings) {
  // Step (2) is an exact linear least squares: ∂chi²/∂(x, y) = 0 at its result.
  testing::Simulation s;
  s.landmarks = 6;
  s.pose_prior = true;
  s.start_noise = 0.3;
  const testing::SimulatedGraph sim = testing::simulate(s);
  const Graph& graph = sim.graph;
  const auto worst_position_derivative = [&](const datasets::Estimate& x) {
    const double h = 1e-6;
    double worst = 0;
    for (std::size_t i = 0; i < graph.num_nodes(); ++i) {
      for (int c = 0; c < 2; ++c) {
        datasets::Estimate plus = x;
        datasets::Estimate minus = x;
        plus[i](c) += h;
        minus[i](c) -= h;
        worst = std::max(
            worst, std::abs(datasets::chi2(graph, plus) - datasets::chi2(graph, minus)) / (2 * h));
      }
    }
    return worst;
  };
  EXPECT_LT(worst_position_derivative(rotation_first_guess(graph)), 1e-4);
  // Not a property of any estimate: at the dead-reckoning start the derivative is large.
  EXPECT_GT(worst_position_derivative(odometry_guess(graph)), 1.0);
}

TEST(RotationFirstGuess, IsForTwoDimensionalGraphsOnly) {
  Graph graph;
  datasets::Node n;
  n.kind = datasets::NodeKind::kPoint3;
  n.value = Eigen::Vector3d(1, 2, 3);
  graph.add_node(n);
  EXPECT_THROW(rotation_first_guess(graph), std::invalid_argument);
}

// Largest distance between two 3-D estimates: positions in metres, rotations by the angle
// of R_aᵀ R_b.
double max_difference3(const Graph& graph, const datasets::Estimate& a,
                       const datasets::Estimate& b) {
  double d = 0;
  for (std::size_t i = 0; i < graph.num_nodes(); ++i) {
    d = std::max(d, (a[i].head<3>() - b[i].head<3>()).cwiseAbs().maxCoeff());
    if (graph.nodes()[i].kind != datasets::NodeKind::kPose3) continue;
    const g::Pose3d pa = g::from_vector(g::Vec7<double>(a[i]));
    const g::Pose3d pb = g::from_vector(g::Vec7<double>(b[i]));
    d = std::max(d, g::so3_log(g::Quaternion<double>(pa.q.inverse() * pb.q)).norm());
  }
  return d;
}

// Every node but the first moved to a random pose (rotation anywhere in SO(3)) or point.
void scramble(Graph& graph, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (std::size_t i = 1; i < graph.num_nodes(); ++i) {
    datasets::Node& node = graph.mutable_node(i);
    const Eigen::Vector3d t(10 * noise(rng), 10 * noise(rng), 10 * noise(rng));
    if (node.kind == datasets::NodeKind::kPose3) {
      g::Pose3d p;
      p.t = t;
      p.q = g::Quaternion<double>(Eigen::Vector4d(noise(rng), noise(rng), noise(rng), noise(rng)))
                .normalized();
      node.value = g::to_vector(p);
    } else {
      node.value = t;
    }
  }
}

TEST(ChordalGuess, RecoversANoiseFreeGraphFromAnArbitraryStart) {
  // Both steps are exact without noise: the relaxation's minimum is the true rotations
  // (zero residual), already in SO(3), and the positions solve a consistent linear system.
  testing::Simulation s;
  s.poses = 40;
  s.loops = 15;
  s.landmarks = 6;
  s.noise = 0.0;
  for (const bool prior : {false, true}) {
    for (const unsigned seed : {1u, 2u, 3u}) {
      s.seed = seed;
      s.pose_prior = prior;  // the gauge from a pose prior instead of an anchor
      testing::SimulatedGraph sim = testing::simulate3d(s);
      scramble(sim.graph, seed);
      if (prior) sim.graph.mutable_node(0).value = sim.graph.nodes()[5].value;
      ASSERT_GT(datasets::chi2(sim.graph), 1e3);
      const datasets::Estimate x = chordal_guess(sim.graph);
      EXPECT_LT(max_difference3(sim.graph, x, sim.truth), 1e-9)
          << "seed " << seed << (prior ? " with a pose prior" : "");
      EXPECT_LT(datasets::chi2(sim.graph, x), 1e-12);
    }
  }
}

// A 2-D pose graph written as a planar 3-D one: poses (x, y, 0) turned about z by θ, and
// the information of (x, y, θ) carried to g2o's (t, vec q) error, whose q_z = sin(θ/2)
// ≈ θ/2 (so Ω_qzqz = 4 Ω_θθ, Ω_tqz = 2 Ω_tθ), the out-of-plane directions with
// information 1e8 (so that the isotropic rotation weight is the heading's alone).
Graph planar_3d(const Graph& graph2) {
  const auto lift = [](const datasets::NodeValue& v) {
    g::Pose3d p;
    p.t = Eigen::Vector3d(v(0), v(1), 0.0);
    p.q = g::Quaternion<double>(Eigen::AngleAxisd(v(2), Eigen::Vector3d::UnitZ()));
    return datasets::NodeValue(g::to_vector(p));
  };
  Graph graph3;
  for (datasets::Node node : graph2.nodes()) {
    node.kind = datasets::NodeKind::kPose3;
    node.value = lift(node.value);
    graph3.add_node(node);
  }
  for (datasets::Edge edge : graph2.edges()) {
    edge.kind = datasets::EdgeKind::kRelativePose3;
    const Eigen::Matrix3d W2 = edge.information;
    edge.z = lift(edge.z);
    const int index[3] = {0, 1, 5};
    const double scale[3] = {1.0, 1.0, 2.0};
    Eigen::MatrixXd W3 = 1e8 * Eigen::MatrixXd::Identity(6, 6);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) W3(index[r], index[c]) = scale[r] * scale[c] * W2(r, c);
    }
    edge.information = W3;
    graph3.add_edge(edge);
  }
  return graph3;
}

TEST(ChordalGuess, OnAPlanarGraphAgreesWithTheRotationFirstStart) {
  // The chordal relaxation of planar rotations and LAGO's linear heading estimate both
  // minimise the same weighted loop misclosures, to second order in the residual angles:
  // with measurement noise σ = 0.01 the two starts differ by O(σ²)·(path length) at most.
  testing::Simulation s;
  s.poses = 40;
  s.loops = 15;
  s.noise = 0.01;
  s.correlated = false;
  for (const unsigned seed : {1u, 2u, 3u}) {
    s.seed = seed;
    const testing::SimulatedGraph sim = testing::simulate(s);
    const Graph graph3 = planar_3d(sim.graph);
    const datasets::Estimate lago = rotation_first_guess(sim.graph);
    const datasets::Estimate chordal = chordal_guess(graph3);
    double position = 0;
    double heading = 0;
    for (std::size_t i = 0; i < sim.graph.num_nodes(); ++i) {
      const g::Pose3d p = g::from_vector(g::Vec7<double>(chordal[i]));
      EXPECT_NEAR(p.t.z(), 0.0, 1e-12);
      EXPECT_NEAR(std::abs(p.q.w() * p.q.w() + p.q.z() * p.q.z()), 1.0, 1e-12)
          << "rotation " << i << " leaves the plane";
      position = std::max(position, (p.t.head<2>() - lago[i].head<2>()).norm());
      heading =
          std::max(heading, std::abs(g::wrap_angle(2 * std::atan2(p.q.z(), p.q.w()) - lago[i](2))));
    }
    EXPECT_LT(heading, 1e-3) << "seed " << seed;
    EXPECT_LT(position, 1e-2) << "seed " << seed;
    // Not a property of any pair of starts: the dead reckoning is much further away.
    double odometry = 0;
    for (std::size_t i = 0; i < sim.graph.num_nodes(); ++i) {
      odometry =
          std::max(odometry, (sim.graph.nodes()[i].value.head<2>() - lago[i].head<2>()).norm());
    }
    EXPECT_GT(odometry, 10 * position) << "seed " << seed;
  }
}

datasets::Node pose3_node(int id, double x) {
  datasets::Node n;
  n.id = id;
  n.kind = datasets::NodeKind::kPose3;
  g::Pose3d p;
  p.t = Eigen::Vector3d(x, 0, 0);
  n.value = g::to_vector(p);
  n.line = static_cast<std::size_t>(id + 1);
  return n;
}

datasets::Edge between(datasets::NodeId a, datasets::NodeId b, const Graph& graph) {
  datasets::Edge e;
  e.kind = datasets::EdgeKind::kRelativePose3;
  e.nodes = {a, b};
  e.z = g::to_vector(g::tail_to_tail(g::from_vector(g::Vec7<double>(graph.node(a).value)),
                                     g::from_vector(g::Vec7<double>(graph.node(b).value))));
  e.information = Eigen::MatrixXd::Identity(6, 6);
  return e;
}

// Poses 0 and 1 joined by an EDGE_SE3:QUAT, pose 2 (and pose 3 with `pair`) seen from
// pose 1 only through three landmarks: one connected graph whose later rotations no
// relative-pose edge reaches.
Graph joined_by_points_only(bool pair) {
  Graph graph("graph.g2o");
  for (int i = 0; i < (pair ? 4 : 3); ++i) graph.add_node(pose3_node(i, i));
  for (int l = 0; l < 3; ++l) {
    datasets::Node n;
    n.id = 10 + l;
    n.kind = datasets::NodeKind::kPoint3;
    n.value = Eigen::Vector3d(1.0 + l, 2.0, l);
    graph.add_node(n);
  }
  graph.add_edge(between(0, 1, graph));
  if (pair) graph.add_edge(between(2, 3, graph));
  for (const int pose : {1, 2}) {
    for (int l = 0; l < 3; ++l) {
      datasets::Edge e;
      e.kind = datasets::EdgeKind::kPosePoint3;
      e.nodes = {pose, 10 + l};
      e.z = graph.node(10 + l).value - graph.node(pose).value.head<3>();
      e.information = Eigen::Matrix3d::Identity();
      graph.add_edge(e);
    }
  }
  return graph;
}

TEST(ChordalGuess, NamesAPoseWhoseRotationNoRelativePoseEdgeReaches) {
  try {
    chordal_guess(joined_by_points_only(false));
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("graph.g2o: chordal initialisation: node 2"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("at line 3"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("no EDGE_SE3:QUAT edge or pose prior"));
  }
  try {
    chordal_guess(joined_by_points_only(true));
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("node 2"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("fall apart into pieces"));
  }
}

TEST(ChordalGuess, RefusesA3dGraphWithoutRelativePoseEdgesOrMixedDimensions) {
  Graph one("one.g2o");
  one.add_node(pose3_node(0, 0.0));
  try {
    chordal_guess(one);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("one.g2o: chordal initialisation: the graph has "
                                               "no 3-D relative-pose edge (EDGE_SE3:QUAT)"));
  }
  // Poses of both dimensions: neither relaxation applies.
  Graph mixed("mixed.g2o");
  mixed.add_node(pose3_node(0, 0.0));
  datasets::Node planar;
  planar.id = 1;
  planar.kind = datasets::NodeKind::kPose2;
  planar.value = datasets::NodeValue::Zero(3);
  mixed.add_node(planar);
  try {
    chordal_guess(mixed);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("needs a 2-D or a 3-D graph"));
  }
}

TEST(ChordalGuess, In2dRecoversANoiseFreeGraphFromAPoorStart) {
  expect_recovers_noise_free_graphs(&chordal_guess);
}

TEST(ChordalGuess, In2dAgreesWithTheRotationFirstStartAtLowNoise) {
  // Where no loop closure's angle is unwrapped wrongly, the two heading estimates minimise
  // the same weighted misclosures to second order in the residual angles, and the
  // positions are solved the same way given them.
  testing::Simulation s;
  s.poses = 40;
  s.loops = 15;
  s.landmarks = 6;
  s.noise = 0.01;
  for (const unsigned seed : {1u, 2u, 3u}) {
    s.seed = seed;
    const testing::SimulatedGraph sim = testing::simulate(s);
    const datasets::Estimate lago = rotation_first_guess(sim.graph);
    const datasets::Estimate chordal = chordal_guess(sim.graph);
    double position = 0;
    double heading = 0;
    double odometry = 0;
    for (std::size_t i = 0; i < sim.graph.num_nodes(); ++i) {
      position = std::max(position, (chordal[i].head<2>() - lago[i].head<2>()).norm());
      odometry =
          std::max(odometry, (sim.graph.nodes()[i].value.head<2>() - lago[i].head<2>()).norm());
      if (sim.graph.nodes()[i].kind == datasets::NodeKind::kPose2) {
        heading = std::max(heading, std::abs(g::wrap_angle(chordal[i](2) - lago[i](2))));
      }
    }
    EXPECT_LT(heading, 1e-3) << "seed " << seed;
    EXPECT_LT(position, 1e-2) << "seed " << seed;
    EXPECT_GT(odometry, 10 * position) << "seed " << seed;  // not true of any two estimates
  }
}

TEST(ChordalGuess, In2dAPosePriorSetsTheHeadings) {
  // A prior on pose 0 at a rotated frame (and no fixed node): the chordal headings follow
  // it, as the rotation-first ones do.
  testing::Simulation s;
  s.poses = 20;
  s.loops = 5;
  s.noise = 0.0;
  s.pose_prior = true;
  s.start_noise = 0.5;
  const testing::SimulatedGraph sim = testing::simulate(s);
  const datasets::Estimate x = chordal_guess(sim.graph);
  EXPECT_LT(max_difference(sim.graph, x, sim.truth), 1e-9);
  EXPECT_LT(max_difference(sim.graph, x, rotation_first_guess(sim.graph)), 1e-9);
}

// On the noisier Manhattan variants the breadth-first tree of rotation-first unwraps some
// loop closures' angles wrongly, and Gauss–Newton from that start ends in a minimum with
// headings near ±π off their edges; the chordal start unwraps nothing.
TEST(ChordalGuess, OnInputM3500bLeadsToAMinimumFarBelowRotationFirsts) {
  const char* name = "2d/input_M3500b_g2o.g2o";
  if (!testing::have_dataset(name)) GTEST_SKIP() << name << " not in " << SMAP_DATA_DIR;
  const Graph& graph = testing::dataset(name);
  BatchOptions options;
  options.initial_guess = InitialGuess::kRotationFirst;
  const BatchResult rotation_first = solve(graph, options);
  options.initial_guess = InitialGuess::kChordal;
  const BatchResult chordal = solve(graph, options);
  EXPECT_EQ(default_initial_guess(graph), InitialGuess::kChordal);
  ASSERT_TRUE(chordal.converged) << chordal.message;
  EXPECT_LT(chordal.final_chi2, 0.6 * rotation_first.final_chi2)
      << chordal.final_chi2 << " against " << rotation_first.final_chi2;
  EXPECT_LT(3 * chordal.iterations, rotation_first.iterations);
}

}  // namespace
}  // namespace smap::batch_ls
