#include "smap/batch_ls/initialization.h"

#include <Eigen/Cholesky>
#include <Eigen/CholmodSupport>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <deque>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "smap/batch_ls/cost_functions.h"
#include "smap/batch_ls/problem.h"
#include "smap/datasets/describe.h"
#include "smap/geometry/angle.h"
#include "smap/geometry/errors3.h"
#include "smap/geometry/parameters.h"
#include "smap/geometry/point2.h"
#include "smap/geometry/point3.h"
#include "smap/geometry/pose2.h"
#include "smap/geometry/pose3.h"

namespace smap::batch_ls {

namespace {

namespace g = smap::geometry;
using datasets::Edge;
using datasets::EdgeKind;
using datasets::Estimate;
using datasets::Graph;
using datasets::NodeKind;

constexpr double kTwoPi = 2.0 * g::kPi<double>;

// The information an edge is weighted with, exact edges as in CostOptions.
Eigen::MatrixXd weight_of(const Edge& edge) {
  const int n = datasets::error_size(edge);
  if (!edge.exact) return edge.information;
  const double w = CostOptions{}.exact_sqrt_weight;
  return w * w * Eigen::MatrixXd::Identity(n, n);
}

// The names the solvers of this file give in their errors.
constexpr const char* kRotationFirst = "rotation-first initialisation";
constexpr const char* kChordal = "chordal initialisation";

// Sparse symmetric normal equations H X = B over `size` unknowns and `columns` right-hand
// sides (one for a scalar or position system, three for the rows of the rotations),
// assembled blockwise.
class NormalEquations {
 public:
  NormalEquations(int size, const char* method, int columns = 1)
      : size_(size), method_(method), b_(Eigen::MatrixXd::Zero(size, columns)) {}

  // Templates over the block's type: the blocks are fixed-size (1×1 to 3×3), and a dynamic
  // argument would allocate for every edge (rotation-first on intel.g2o spent a third of its
  // instructions in malloc and free; bench/RESULTS.md "Outside the solver").
  // Only the lower triangle is kept: the factorisation reads no other.
  template <typename Derived>
  void add_block(int row, int col, const Eigen::MatrixBase<Derived>& M) {
    for (Eigen::Index r = 0; r < M.rows(); ++r) {
      for (Eigen::Index c = 0; c < M.cols(); ++c) {
        const int i = row + static_cast<int>(r);
        const int j = col + static_cast<int>(c);
        if (i >= j) triplets_.emplace_back(i, j, M(r, c));
      }
    }
  }
  // Room for `terms` pairwise terms over blocks of `block` unknowns: two lower-triangular
  // diagonal blocks and one full off-diagonal block each.
  void reserve(std::size_t terms, int block) {
    const auto n = static_cast<std::size_t>(block);
    triplets_.reserve(terms * (n * (n + 1) + n * n));
  }
  template <typename Derived>
  void add_rhs(int row, const Eigen::MatrixBase<Derived>& v) {
    for (Eigen::Index r = 0; r < v.rows(); ++r) {
      for (Eigen::Index c = 0; c < v.cols(); ++c) b_(row + r, c) += v(r, c);
    }
  }

  Eigen::MatrixXd solve(const char* what) const {
    if (size_ == 0) return Eigen::MatrixXd(0, b_.cols());
    Eigen::SparseMatrix<double> H(size_, size_);
    H.setFromTriplets(triplets_.begin(), triplets_.end());
    // CHOLMOD's simplicial LLᵀ on the AMD ordering alone (as Ceres orders the solve's own
    // systems). Eigen's SimplicialLDLT took twice as long for the whole start on killian
    // and input_M3500 (0.056 s against 0.025 s, 0.044 s against 0.021 s), most of it
    // forming H + Hᵀ for its AMD (perf); CHOLMOD's own choice of a supernodal factor was
    // slower than the simplicial one on sphere2500 (0.115 s against 0.088 s) and smallGrid3D.
    Eigen::CholmodDecomposition<Eigen::SparseMatrix<double>, Eigen::Lower> cholesky;
    cholesky.cholmod().nmethods = 1;
    cholesky.cholmod().method[0].ordering = CHOLMOD_AMD;
    cholesky.setMode(Eigen::CholmodSimplicialLLt);
    cholesky.compute(H);
    if (cholesky.info() != Eigen::Success) {
      throw std::runtime_error(std::string(method_) + ": the " + what + " system is singular");
    }
    Eigen::MatrixXd x = cholesky.solve(b_);
    if (!x.allFinite()) {
      throw std::runtime_error(std::string(method_) + ": the " + what +
                               " system has no finite solution");
    }
    return x;
  }

 private:
  int size_;
  const char* method_;
  Eigen::MatrixXd b_;
  std::vector<Eigen::Triplet<double>> triplets_;
};

template <int N>
using Vec = Eigen::Matrix<double, N, 1>;
template <int N>
using Mat = Eigen::Matrix<double, N, N>;

// Adds min (A u − c)ᵀ W (A u − c) with u = x_b − x_a (or u = x_b when `unary`), where
// var_* < 0 marks a known node whose value is given (known_*). N is the size of u; callers
// name it (add_linear_term<2>(…)), so that expressions and blocks convert to fixed size.
template <int N>
void add_linear_term(NormalEquations& eq, int var_a, const Vec<N>& known_a, int var_b,
                     const Vec<N>& known_b, bool unary, const Mat<N>& A, const Vec<N>& c,
                     const Mat<N>& W) {
  const Mat<N> M = A.transpose() * W * A;
  const Vec<N> rhs = A.transpose() * W * c;
  if (unary) {
    if (var_b >= 0) {
      eq.add_block(var_b, var_b, M);
      eq.add_rhs(var_b, rhs);
    }
    return;
  }
  if (var_b >= 0) {
    eq.add_block(var_b, var_b, M);
    eq.add_rhs(var_b, var_a >= 0 ? rhs : Vec<N>(rhs + M * known_a));
  }
  if (var_a >= 0) {
    eq.add_block(var_a, var_a, M);
    eq.add_rhs(var_a, var_b >= 0 ? Vec<N>(-rhs) : Vec<N>(M * known_b - rhs));
  }
  if (var_a >= 0 && var_b >= 0) {
    eq.add_block(var_a, var_b, -M);
    eq.add_block(var_b, var_a, -M);
  }
}

// Adds the chordal relaxation's edge term min w ‖X_b − M X_a‖²_F over unknown N×C blocks
// X_a, X_b (at rows var_*; var_* < 0 marks a known block, given as known_*), M orthogonal
// (MᵀM = I, so both diagonal blocks are w I): in 2-D X = (cos θ, sin θ) and M = R(z_φ), in
// 3-D X = Rᵀ and M = R_ijᵀ.
template <int N, int C>
void add_rotation_term(NormalEquations& eq, int var_a, const Eigen::Matrix<double, N, C>& known_a,
                       int var_b, const Eigen::Matrix<double, N, C>& known_b, const Mat<N>& M,
                       double w) {
  const Mat<N> I = Mat<N>::Identity();
  if (var_a >= 0) {
    eq.add_block(var_a, var_a, w * I);
    if (var_b < 0) eq.add_rhs(var_a, w * M.transpose() * known_b);
  }
  if (var_b >= 0) {
    eq.add_block(var_b, var_b, w * I);
    if (var_a < 0) eq.add_rhs(var_b, w * M * known_a);
  }
  if (var_a >= 0 && var_b >= 0) {
    eq.add_block(var_b, var_a, Mat<N>(-w * M));
    eq.add_block(var_a, var_b, Mat<N>(-w * M.transpose()));
  }
}

// Marginal information of the heading of a 3×3 pose information (LAGO's weight):
// 1 / (W⁻¹)_θθ, the Schur complement W_θθ − W_θt W_tt⁻¹ W_tθ.
double heading_weight(const Mat<3>& W) {
  const Eigen::LLT<Mat<3>> llt(W);
  if (llt.info() != Eigen::Success) return W(2, 2);
  const Eigen::LLT<Mat<2>> tt(W.topLeftCorner<2, 2>());
  const Vec<2> cross = W.topRightCorner<2, 1>();
  return W(2, 2) - cross.dot(tt.solve(cross));
}

// The translation part of a pose error [r_t; c] with c a known angular error: the
// Ω-weighted square equals (r_t + s)ᵀ Ω_tt (r_t + s) + const with s = c Ω_tt⁻¹ Ω_tφ, so
// a linear residual r_t = A u − b becomes A u − (b − s).
Eigen::Vector2d cross_term_shift(const Eigen::MatrixXd& W, double c) {
  const Eigen::Matrix2d W_tt = W.topLeftCorner<2, 2>();
  const Eigen::FullPivLU<Eigen::Matrix2d> lu(W_tt);
  if (!lu.isInvertible()) return Eigen::Vector2d::Zero();
  return c * lu.solve(Eigen::Vector2d(W.block<2, 1>(0, 2)));
}

// A 3-D pose from g2o's 7-vector (x, y, z, qx, qy, qz, qw), the quaternion normalised.
g::Pose3d pose3_value(const datasets::NodeValue& v) { return g::from_vector(g::Vec7<double>(v)); }

// Isotropic weight of an edge's rotation, κ = 3 / tr(Σ_RR) with Σ = Ω⁻¹ (the marginal
// covariance of the rotation part; for g2o's vec(q) error, about half the angle, the
// scale is common to every edge and leaves the minimiser unchanged). An indefinite Ω (an
// exact edge is weighted by weight_of) falls back to its rotation block.
double rotation_weight(const Eigen::MatrixXd& W) {
  const Eigen::LLT<Eigen::MatrixXd> llt(W);
  if (llt.info() != Eigen::Success) return W.bottomRightCorner<3, 3>().trace() / 3.0;
  const Eigen::MatrixXd covariance = llt.solve(Eigen::MatrixXd::Identity(6, 6));
  return 3.0 / covariance.bottomRightCorner<3, 3>().trace();
}

// The rotation nearest to M in the Frobenius norm, U diag(1, 1, det(U Vᵀ)) Vᵀ for the SVD
// M = U S Vᵀ: the projection that turns the chordal relaxation's matrices into rotations.
Eigen::Matrix3d project_to_so3(const Eigen::Matrix3d& M) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

// The 3-D form of cross_term_shift(): for a 6-D error [r_t; c] with c the (now constant)
// rotation error, s = Ω_tt⁻¹ Ω_tR c, so that the Ω-weighted square is
// (r_t + s)ᵀ Ω_tt (r_t + s) + const.
Eigen::Vector3d cross_term_shift3(const Eigen::MatrixXd& W, const Eigen::Vector3d& c) {
  const Eigen::Matrix3d W_tt = W.topLeftCorner<3, 3>();
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(W_tt);
  if (!lu.isInvertible()) return Eigen::Vector3d::Zero();
  return lu.solve(Eigen::Matrix3d(W.topRightCorner<3, 3>()) * c);
}

// Headings summed along a breadth-first spanning tree of the relative-pose edges, from the
// `sources` (held poses) outwards, not wrapped: the fewest edges between any pose and a
// source, hence the least accumulated heading noise, which is what unwrapping a measured
// angle against the tree needs. Poses no source reaches start a tree of their own.
std::vector<double> tree_headings(const Graph& graph, const Estimate& x,
                                  const std::vector<bool>& sources) {
  const std::size_t n = graph.num_nodes();
  const auto incidence = graph.incidence();
  std::vector<double> theta(n, 0.0);
  std::vector<bool> reached(n, false);
  std::deque<std::size_t> queue;
  const auto grow = [&]() {
    while (!queue.empty()) {
      const std::size_t a = queue.front();
      queue.pop_front();
      for (const std::size_t e : incidence[a]) {
        const Edge& edge = graph.edges()[e];
        if (edge.kind != EdgeKind::kRelativePose2) continue;
        const std::size_t i = graph.index_of(edge.nodes[0]);
        const std::size_t j = graph.index_of(edge.nodes[1]);
        const std::size_t b = i == a ? j : i;
        if (reached[b]) continue;
        reached[b] = true;
        theta[b] = i == a ? theta[a] + edge.z(2) : theta[a] - edge.z(2);
        queue.push_back(b);
      }
    }
  };
  for (int pass = 0; pass < 2; ++pass) {
    for (std::size_t i = 0; i < n; ++i) {
      if (reached[i] || graph.nodes()[i].kind != NodeKind::kPose2) continue;
      if (pass == 0 && !sources[i]) continue;
      reached[i] = true;
      theta[i] = x[i](2);
      queue.push_back(i);
      if (pass == 1) grow();
    }
    grow();
  }
  return theta;
}

}  // namespace

datasets::NodeValue compose_from_creator(const Graph& graph, std::size_t e, std::size_t node,
                                         const datasets::NodeValue& other) {
  const Edge& edge = graph.edges()[e];
  const std::size_t b = graph.index_of(edge.nodes[1]);
  switch (edge.kind) {
    case EdgeKind::kRelativePose2: {
      const g::Pose2d z = g::pose2_of(edge.z);
      return b == node ? g::compose(g::pose2_of(other), z)
                       : g::compose(g::pose2_of(other), g::inverse(z));
    }
    case EdgeKind::kPosePoint2:
      return g::transform_from(g::pose2_of(other), g::point2_of(edge.z));
    case EdgeKind::kRelativePose3: {
      const g::Pose3d z = g::pose3_of(edge.z);
      return g::to_vector(b == node ? g::compose(g::pose3_of(other), z)
                                    : g::compose(g::pose3_of(other), g::inverse(z)));
    }
    case EdgeKind::kPosePoint3:
      return g::transform_from(g::pose3_of(other), g::point3_of(edge.z));
    default:
      break;
  }
  throw std::invalid_argument(std::string("cannot compose a node from a ") +
                              datasets::to_string(edge.kind) + " edge");
}

Estimate odometry_guess(const Graph& graph, const Estimate& seed) {
  if (seed.size() != graph.num_nodes()) {
    throw std::invalid_argument("seed estimate has " + std::to_string(seed.size()) +
                                " nodes, graph has " + std::to_string(graph.num_nodes()));
  }
  Estimate x = seed;
  const datasets::Arrival arrival = graph.arrival();
  for (const std::size_t i : arrival.node_order) {
    const datasets::Node& node = graph.nodes()[i];
    if (node.fixed || !arrival.creator[i]) continue;
    const Edge& edge = graph.edges()[*arrival.creator[i]];
    const std::size_t a = graph.index_of(edge.nodes[0]);
    const std::size_t b = graph.index_of(edge.nodes[1]);
    try {
      x[i] = compose_from_creator(graph, *arrival.creator[i], i, x[b == i ? a : b]);
    } catch (const std::invalid_argument& error) {
      throw std::invalid_argument(std::string("odometry guess: ") + error.what());
    }
  }
  return x;
}

Estimate odometry_guess(const Graph& graph) { return odometry_guess(graph, graph.values()); }

namespace {

// (1) of rotation-first: headings by linear least squares, each measured angle unwrapped
// against the breadth-first tree of tree_headings() (held headings keep x's values).
void unwrapped_headings(const Graph& graph, const std::vector<bool>& hold_heading,
                        const std::vector<int>& heading_var, int headings, Estimate& x) {
  const std::size_t n = graph.num_nodes();
  const std::vector<double> tree = tree_headings(graph, x, hold_heading);
  NormalEquations angles(headings, kRotationFirst);
  angles.reserve(graph.num_edges(), 1);
  const auto scalar = [](double v) { return Vec<1>::Constant(v); };
  const Mat<1> one = Mat<1>::Identity();
  for (const Edge& edge : graph.edges()) {
    const std::size_t a = graph.index_of(edge.nodes[0]);
    if (edge.kind == EdgeKind::kRelativePose2) {
      const std::size_t b = graph.index_of(edge.nodes[1]);
      const double z_phi = edge.z(2);
      const double k = std::round((tree[b] - tree[a] - z_phi) / kTwoPi);
      add_linear_term<1>(angles, heading_var[a], scalar(x[a](2)), heading_var[b], scalar(x[b](2)),
                         false, one, scalar(z_phi + kTwoPi * k),
                         Mat<1>::Constant(heading_weight(weight_of(edge))));
    } else if (edge.kind == EdgeKind::kPrior && graph.nodes()[a].kind == NodeKind::kPose2) {
      const double z_phi = edge.z(2);
      const double k = std::round((tree[a] - z_phi) / kTwoPi);
      add_linear_term<1>(angles, -1, Vec<1>::Zero(), heading_var[a], Vec<1>::Zero(), true, one,
                         scalar(z_phi + kTwoPi * k),
                         Mat<1>::Constant(heading_weight(weight_of(edge))));
    }
  }
  const Eigen::VectorXd theta = angles.solve("heading");
  for (std::size_t i = 0; i < n; ++i) {
    if (heading_var[i] >= 0) x[i](2) = theta(heading_var[i]);
  }
}

// (1) of the 2-D chordal guess: the chordal relaxation of the headings [Martinec & Pajdla
// 2007; Carlone et al., ICRA 2015, in 2-D]. A heading θ is the unit complex number
// u = (cos θ, sin θ), and an edge's rotation R_b = R_a R(z_φ) reads u_b = R(z_φ) u_a, linear
// in the u; min Σ κ ‖u_b − R(z_φ) u_a‖² (+ Σ κ ‖u_a − u(z_φ)‖² over pose priors) over
// unconstrained 2-vectors (½‖R_b − R_a R(z_φ)‖²_F), κ the heading's marginal information as
// in rotation-first, then θ = atan2(u_y, u_x). No angle is unwrapped: where the heading
// noise is large enough for a breadth-first tree to unwrap loop closures wrongly
// (input_M3500b, M3500c) this lands in a far lower basin (bench/RESULTS.md "2-D chordal start").
void chordal_headings(const Graph& graph, const std::vector<int>& heading_var, int headings,
                      Estimate& x) {
  const std::size_t n = graph.num_nodes();
  NormalEquations rotations(2 * headings, kChordal);
  rotations.reserve(graph.num_edges(), 2);
  const auto u = [](double theta) { return Vec<2>(std::cos(theta), std::sin(theta)); };
  for (const Edge& edge : graph.edges()) {
    const std::size_t a = graph.index_of(edge.nodes[0]);
    if (edge.kind == EdgeKind::kRelativePose2) {
      const std::size_t b = graph.index_of(edge.nodes[1]);
      const double w = heading_weight(weight_of(edge));
      add_rotation_term<2, 1>(rotations, heading_var[a] < 0 ? -1 : 2 * heading_var[a], u(x[a](2)),
                              heading_var[b] < 0 ? -1 : 2 * heading_var[b], u(x[b](2)),
                              g::rotation2(edge.z(2)), w);
    } else if (edge.kind == EdgeKind::kPrior && graph.nodes()[a].kind == NodeKind::kPose2 &&
               heading_var[a] >= 0) {
      const double w = heading_weight(weight_of(edge));
      rotations.add_block(2 * heading_var[a], 2 * heading_var[a], w * Mat<2>::Identity());
      rotations.add_rhs(2 * heading_var[a], w * u(edge.z(2)));
    }
  }
  const Eigen::VectorXd v = rotations.solve("rotation");
  for (std::size_t i = 0; i < n; ++i) {
    if (heading_var[i] < 0) continue;
    x[i](2) = std::atan2(v(2 * heading_var[i] + 1), v(2 * heading_var[i]));
  }
}

// How planar_guess() estimates the headings.
enum class Headings : std::uint8_t {
  kUnwrapped,  ///< rotation-first: angles unwrapped against a breadth-first tree, then LS
  kChordal,    ///< the chordal relaxation: unit complex numbers by LS, then normalised
};

// The 2-D guesses: headings (by `method`), then positions given them (rotation_first_guess,
// chordal_guess in 2-D).
Estimate planar_guess(const Graph& graph, const Estimate& seed, Headings method) {
  const char* name = method == Headings::kChordal ? kChordal : kRotationFirst;
  const std::size_t n = graph.num_nodes();
  const Gauge gauge = choose_gauge(graph, true);
  Estimate x = odometry_guess(graph, seed);

  std::vector<bool> held(n, false);
  for (const std::size_t i : gauge.anchors) held[i] = true;
  for (const std::size_t i : gauge.fixed) held[i] = true;
  std::vector<bool> has_heading_term(n, false);
  std::vector<bool> has_position_term(n, false);
  std::vector<bool> has_pose_prior(n, false);
  std::vector<bool> has_prior(n, false);
  for (const Edge& edge : graph.edges()) {
    const std::size_t a = graph.index_of(edge.nodes[0]);
    switch (edge.kind) {
      case EdgeKind::kRelativePose2:
        has_heading_term[a] = has_heading_term[graph.index_of(edge.nodes[1])] = true;
        has_position_term[a] = has_position_term[graph.index_of(edge.nodes[1])] = true;
        break;
      case EdgeKind::kPosePoint2:
        has_position_term[a] = has_position_term[graph.index_of(edge.nodes[1])] = true;
        break;
      case EdgeKind::kPrior:
        has_prior[a] = has_position_term[a] = true;
        if (graph.nodes()[a].kind == NodeKind::kPose2)
          has_pose_prior[a] = has_heading_term[a] = true;
        break;
      default:
        break;
    }
  }
  // A component whose heading (position) nothing references holds its first pose's.
  std::vector<bool> hold_heading = held;
  std::vector<bool> hold_position = held;
  for (const std::vector<std::size_t>& component : graph.connected_components()) {
    bool heading_ref = false;
    bool position_ref = false;
    std::optional<std::size_t> first_pose;
    for (const std::size_t i : component) {
      const bool pose = graph.nodes()[i].kind == NodeKind::kPose2;
      if (pose && !first_pose) first_pose = i;
      heading_ref = heading_ref || (pose && (held[i] || has_pose_prior[i]));
      position_ref = position_ref || held[i] || has_prior[i];
    }
    if (!first_pose) continue;
    if (!heading_ref) hold_heading[*first_pose] = true;
    if (!position_ref) hold_position[*first_pose] = true;
  }

  std::vector<int> heading_var(n, -1);
  int headings = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (graph.nodes()[i].kind == NodeKind::kPose2 && has_heading_term[i] && !hold_heading[i]) {
      heading_var[i] = headings++;
    }
  }
  if (method == Headings::kChordal) {
    chordal_headings(graph, heading_var, headings, x);
  } else {
    unwrapped_headings(graph, hold_heading, heading_var, headings, x);
  }

  // (2) Positions given the headings.
  std::vector<int> position_var(n, -1);
  int positions = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (has_position_term[i] && !hold_position[i]) {
      position_var[i] = positions;
      positions += 2;
    }
  }
  NormalEquations translations(positions, name);
  translations.reserve(graph.num_edges(), 2);
  const auto t = [&](std::size_t i) -> Vec<2> { return x[i].head<2>(); };
  for (const Edge& edge : graph.edges()) {
    const std::size_t a = graph.index_of(edge.nodes[0]);
    const Eigen::MatrixXd W = weight_of(edge);
    switch (edge.kind) {
      case EdgeKind::kRelativePose2: {
        // r_t = R(z_φ)ᵀ(R(θ_a)ᵀ(t_b − t_a) − z_t), linear in u = t_b − t_a.
        const std::size_t b = graph.index_of(edge.nodes[1]);
        const Eigen::Matrix2d Rz_t = g::rotation2(edge.z(2)).transpose();
        const double c = g::wrap_angle(x[b](2) - x[a](2) - edge.z(2));
        const Eigen::Vector2d offset =
            Rz_t * Eigen::Vector2d(edge.z.head<2>()) - cross_term_shift(W, c);
        add_linear_term<2>(translations, position_var[a], t(a), position_var[b], t(b), false,
                           Rz_t * g::rotation2(x[a](2)).transpose(), offset,
                           W.topLeftCorner<2, 2>());
        break;
      }
      case EdgeKind::kPosePoint2: {
        // r = R(θ_a)ᵀ(l − t_a) − z, linear in u = l − t_a.
        const std::size_t b = graph.index_of(edge.nodes[1]);
        add_linear_term<2>(translations, position_var[a], t(a), position_var[b], t(b), false,
                           g::rotation2(x[a](2)).transpose(), Vec<2>(edge.z.head<2>()), W);
        break;
      }
      case EdgeKind::kPrior: {
        if (graph.nodes()[a].kind == NodeKind::kPose2) {
          const Eigen::Matrix2d Rz_t = g::rotation2(edge.z(2)).transpose();
          const double c = g::wrap_angle(x[a](2) - edge.z(2));
          const Eigen::Vector2d offset =
              Rz_t * Eigen::Vector2d(edge.z.head<2>()) - cross_term_shift(W, c);
          add_linear_term<2>(translations, -1, Vec<2>::Zero(), position_var[a], Vec<2>::Zero(),
                             true, Rz_t, offset, W.topLeftCorner<2, 2>());
        } else {
          add_linear_term<2>(translations, -1, Vec<2>::Zero(), position_var[a], Vec<2>::Zero(),
                             true, Eigen::Matrix2d::Identity(), Vec<2>(edge.z.head<2>()), W);
        }
        break;
      }
      default:
        break;
    }
  }
  const Eigen::VectorXd p = translations.solve("position");
  for (std::size_t i = 0; i < n; ++i) {
    if (position_var[i] >= 0) x[i].head<2>() = p.segment<2>(position_var[i]);
    if (graph.nodes()[i].kind == NodeKind::kPose2) x[i](2) = g::wrap_angle(x[i](2));
  }
  return x;
}

}  // namespace

Estimate rotation_first_guess(const Graph& graph, const Estimate& seed) {
  if (graph.dimension() != 2) {
    throw std::invalid_argument("rotation-first initialisation needs a 2-D graph");
  }
  return planar_guess(graph, seed, Headings::kUnwrapped);
}

Estimate rotation_first_guess(const Graph& graph) {
  return rotation_first_guess(graph, graph.values());
}

Estimate chordal_guess(const Graph& graph, const Estimate& seed) {
  if (graph.dimension() != 2 && graph.dimension() != 3) {
    throw std::invalid_argument(datasets::with_source(
        graph,
        "chordal initialisation needs a 2-D or a 3-D graph (poses and points of one "
        "dimension only)"));
  }
  if (seed.size() != graph.num_nodes()) {
    throw std::invalid_argument("seed estimate has " + std::to_string(seed.size()) +
                                " nodes, graph has " + std::to_string(graph.num_nodes()));
  }
  if (graph.dimension() == 2) return planar_guess(graph, seed, Headings::kChordal);
  const std::size_t n = graph.num_nodes();
  const auto is_pose3 = [&](std::size_t i) { return graph.nodes()[i].kind == NodeKind::kPose3; };
  std::vector<bool> has_rotation_term(n, false);
  std::vector<bool> has_position_term(n, false);
  std::vector<bool> has_pose_prior(n, false);
  std::vector<bool> has_prior(n, false);
  std::size_t relative_edges = 0;
  for (const Edge& edge : graph.edges()) {
    const std::size_t a = graph.index_of(edge.nodes[0]);
    switch (edge.kind) {
      case EdgeKind::kRelativePose3: {
        const std::size_t b = graph.index_of(edge.nodes[1]);
        has_rotation_term[a] = has_rotation_term[b] = true;
        has_position_term[a] = has_position_term[b] = true;
        ++relative_edges;
        break;
      }
      case EdgeKind::kPosePoint3:
        has_position_term[a] = has_position_term[graph.index_of(edge.nodes[1])] = true;
        break;
      case EdgeKind::kPrior:
        has_prior[a] = has_position_term[a] = true;
        if (is_pose3(a)) has_pose_prior[a] = has_rotation_term[a] = true;
        break;
      default:
        break;
    }
  }
  if (relative_edges == 0) {
    throw std::invalid_argument(
        datasets::with_source(graph,
                              "chordal initialisation: the graph has no 3-D relative-pose edge "
                              "(EDGE_SE3:QUAT) to estimate the rotations from"));
  }
  const Gauge gauge = choose_gauge(graph, true);
  Estimate x = seed;
  for (std::size_t i = 0; i < n; ++i) {
    if (is_pose3(i)) x[i] = g::to_vector(pose3_value(x[i]));  // unit quaternions
  }
  std::vector<bool> held(n, false);
  for (const std::size_t i : gauge.anchors) held[i] = true;
  for (const std::size_t i : gauge.fixed) held[i] = true;
  // A component whose rotation (position) nothing references holds its first pose's, as
  // rotation_first_guess() does.
  std::vector<bool> hold_rotation = held;
  std::vector<bool> hold_position = held;
  for (const std::vector<std::size_t>& component : graph.connected_components()) {
    bool rotation_ref = false;
    bool position_ref = false;
    std::optional<std::size_t> first_pose;
    for (const std::size_t i : component) {
      if (is_pose3(i) && !first_pose) first_pose = i;
      rotation_ref = rotation_ref || (is_pose3(i) && (held[i] || has_pose_prior[i]));
      position_ref = position_ref || held[i] || has_prior[i];
    }
    if (!first_pose) continue;
    if (!rotation_ref) hold_rotation[*first_pose] = true;
    if (!position_ref) hold_position[*first_pose] = true;
  }

  // Every estimated rotation must be linked to a held or primed one through relative-pose
  // edges: otherwise the relaxation leaves it free (a singular system) and the message
  // names the pose instead.
  const auto incidence = graph.incidence();
  std::vector<bool> reached(n, false);
  std::deque<std::size_t> queue;
  for (std::size_t i = 0; i < n; ++i) {
    if (is_pose3(i) && (hold_rotation[i] || has_pose_prior[i])) {
      reached[i] = true;
      queue.push_back(i);
    }
  }
  while (!queue.empty()) {
    const std::size_t a = queue.front();
    queue.pop_front();
    for (const std::size_t e : incidence[a]) {
      const Edge& edge = graph.edges()[e];
      if (edge.kind != EdgeKind::kRelativePose3) continue;
      const std::size_t i = graph.index_of(edge.nodes[0]);
      const std::size_t b = i == a ? graph.index_of(edge.nodes[1]) : i;
      if (reached[b]) continue;
      reached[b] = true;
      queue.push_back(b);
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_pose3(i) || reached[i] || incidence[i].empty()) continue;
    throw std::invalid_argument(datasets::with_source(
        graph, "chordal initialisation: " + datasets::describe_node(graph, i) +
                   (has_rotation_term[i]
                        ? " is not linked by EDGE_SE3:QUAT edges to a held pose or a pose prior "
                          "(the relative-pose edges fall apart into pieces), so its rotation is "
                          "undetermined"
                        : " has no EDGE_SE3:QUAT edge or pose prior, so its rotation is "
                          "undetermined")));
  }

  // (1) Rotations by the chordal relaxation [Martinec & Pajdla 2007; Carlone et al. 2015]:
  //   min Σ_ij κ_ij ‖R_j − R_i R_ij‖²_F + Σ_prior κ ‖R_i − R_z‖²_F
  // over unconstrained 3×3 matrices. With X_i = R_iᵀ an edge reads X_j = R_ijᵀ X_i, a linear
  // residual whose normal equations share one matrix H for the three columns of X (the
  // three rows of the rotations); H has blocks κ I on the diagonal and −κ R_ij off it.
  std::vector<int> rotation_var(n, -1);
  int rotation_unknowns = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (is_pose3(i) && has_rotation_term[i] && !hold_rotation[i]) {
      rotation_var[i] = rotation_unknowns;
      rotation_unknowns += 3;
    }
  }
  const auto rotation_t = [&](std::size_t i) -> Eigen::Matrix3d {
    return pose3_value(x[i]).rotation().transpose();
  };
  NormalEquations rotations(rotation_unknowns, kChordal, 3);
  rotations.reserve(graph.num_edges(), 3);
  for (const Edge& edge : graph.edges()) {
    const std::size_t a = graph.index_of(edge.nodes[0]);
    if (edge.kind == EdgeKind::kRelativePose3) {
      const std::size_t b = graph.index_of(edge.nodes[1]);
      const double w = rotation_weight(weight_of(edge));
      add_rotation_term<3, 3>(rotations, rotation_var[a], rotation_t(a), rotation_var[b],
                              rotation_t(b), pose3_value(edge.z).rotation().transpose(), w);
    } else if (edge.kind == EdgeKind::kPrior && is_pose3(a) && rotation_var[a] >= 0) {
      const double w = rotation_weight(weight_of(edge));
      rotations.add_block(rotation_var[a], rotation_var[a], w * Eigen::Matrix3d::Identity());
      rotations.add_rhs(rotation_var[a], w * pose3_value(edge.z).rotation().transpose());
    }
  }
  const Eigen::MatrixXd X = rotations.solve("rotation");
  for (std::size_t i = 0; i < n; ++i) {
    if (rotation_var[i] < 0) continue;
    g::Pose3d p = pose3_value(x[i]);
    p.q = g::Quaternion<double>(project_to_so3(X.block<3, 3>(rotation_var[i], 0).transpose()));
    x[i] = g::to_vector(p);
  }

  // (2) Positions (poses and points) given the rotations: every 3-D residual's
  // translation part is then linear in them, and its Ω-weighted square (with the cross
  // terms to the now constant rotation error) is minimised exactly.
  std::vector<int> position_var(n, -1);
  int positions = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (has_position_term[i] && !hold_position[i]) {
      position_var[i] = positions;
      positions += 3;
    }
  }
  NormalEquations translations(positions, kChordal);
  translations.reserve(graph.num_edges(), 3);
  const auto t = [&](std::size_t i) -> Vec<3> { return x[i].head<3>(); };
  for (const Edge& edge : graph.edges()) {
    const std::size_t a = graph.index_of(edge.nodes[0]);
    const Eigen::MatrixXd W = weight_of(edge);
    switch (edge.kind) {
      case EdgeKind::kRelativePose3: {
        // r_t = R_zᵀ(R_aᵀ(t_b − t_a) − t_z), linear in u = t_b − t_a.
        const std::size_t b = graph.index_of(edge.nodes[1]);
        const g::Pose3d z = pose3_value(edge.z);
        const Eigen::Vector3d c =
            g::relative_pose_error(pose3_value(x[a]), pose3_value(x[b]), z).tail<3>();
        const Eigen::Matrix3d Rz_t = z.rotation().transpose();
        add_linear_term<3>(translations, position_var[a], t(a), position_var[b], t(b), false,
                           Rz_t * pose3_value(x[a]).rotation().transpose(),
                           Rz_t * z.t - cross_term_shift3(W, c), W.topLeftCorner<3, 3>());
        break;
      }
      case EdgeKind::kPosePoint3: {
        // r = R_aᵀ(l − t_a) − z, linear in u = l − t_a.
        const std::size_t b = graph.index_of(edge.nodes[1]);
        add_linear_term<3>(translations, position_var[a], t(a), position_var[b], t(b), false,
                           pose3_value(x[a]).rotation().transpose(), Vec<3>(edge.z.head<3>()), W);
        break;
      }
      case EdgeKind::kPrior: {
        if (is_pose3(a)) {
          // r_t = R_zᵀ(t − t_z).
          const g::Pose3d z = pose3_value(edge.z);
          const Eigen::Vector3d c = g::pose_prior_error(pose3_value(x[a]), z).tail<3>();
          const Eigen::Matrix3d Rz_t = z.rotation().transpose();
          add_linear_term<3>(translations, -1, Vec<3>::Zero(), position_var[a], Vec<3>::Zero(),
                             true, Rz_t, Rz_t * z.t - cross_term_shift3(W, c),
                             W.topLeftCorner<3, 3>());
        } else {
          add_linear_term<3>(translations, -1, Vec<3>::Zero(), position_var[a], Vec<3>::Zero(),
                             true, Eigen::Matrix3d::Identity(), Vec<3>(edge.z.head<3>()), W);
        }
        break;
      }
      default:
        break;
    }
  }
  const Eigen::VectorXd p = translations.solve("position");
  for (std::size_t i = 0; i < n; ++i) {
    if (position_var[i] >= 0) x[i].head<3>() = p.segment<3>(position_var[i]);
  }
  return x;
}

Estimate chordal_guess(const Graph& graph) { return chordal_guess(graph, graph.values()); }

}  // namespace smap::batch_ls
