// Initial guesses for the batch solve (docs/BATCH.md "Initial guesses"): composed
// odometry along the arrival spanning tree, a rotation-first (LAGO-style) guess for 2-D
// graphs and the chordal relaxation of the rotations for 2-D and 3-D graphs. The file's
// own values, or any other estimate (e.g. the filter's), are passed to the solve directly.
#pragma once

#include <cstddef>

#include "smap/datasets/graph.h"

namespace smap::batch_ls {

/// The value of `node` placed by compounding its creator edge `edge` onto `other`, the
/// value of the edge's other node [paper §3.2.1]: x_j = x_i ⊕ z_ij for the edge's second
/// node, x_i = x_j ⊕ ⊖z_ij for its first (2-D and 3-D poses), l = x_i ⊕ z_il for a point.
/// Throws std::invalid_argument for an edge kind that places no node.
datasets::NodeValue compose_from_creator(const datasets::Graph& graph, std::size_t edge,
                                         std::size_t node, const datasets::NodeValue& other);

/// Dead reckoning: every node that has a creator edge (datasets::Arrival — the odometry
/// edge from the previous pose, else the first relative edge to an earlier node; for a
/// point its first observation) is placed by compounding its creator's measurement onto
/// the already placed node [paper §3.2.1]:
///   pose  x_j = x_i ⊕ z_ij   (or x_i = x_j ⊕ ⊖z_ij when the edge points backwards),
///   point l   = x_i ⊕ z_il,
/// in 2-D (geometry/pose2.h, point2.h) and 3-D (pose3.h, point3.h: unit quaternions).
/// Roots (each component's first node) and fixed nodes keep their value in `seed`
/// (aligned with graph.nodes()). The result zeroes the chi² of the creator edges, i.e.
/// it lies on a spanning tree of the graph.
datasets::Estimate odometry_guess(const datasets::Graph& graph, const datasets::Estimate& seed);
datasets::Estimate odometry_guess(const datasets::Graph& graph);

/// Rotation-first initialisation for 2-D graphs (in the spirit of LAGO, Carlone et al.
/// 2014): (1) headings alone, by linear least squares on the relative angles
///   min Σ_ij w_ij (θ_j − θ_i − z_φ,ij − 2π k_ij)²,   w_ij = 1 / (Ω_ij⁻¹)_φφ,
/// with the integers k_ij that unwrap each measured angle against a spanning tree,
/// k_ij = round((θ̄_j − θ̄_i − z_φ)/2π), θ̄ the measured angles summed along a breadth-first
/// tree of the relative-pose edges grown from the held poses (the fewest edges to every
/// pose, hence the least accumulated heading noise; the odometry chain accumulates enough
/// on the noisy M3500 variants to unwrap loop closures wrongly), plus the heading
/// terms of pose priors; (2) positions (poses and points) by linear least squares given
/// the headings: with θ fixed every 2-D residual's translation part is linear in the
/// positions, and its Ω-weighted square (cross terms with the now constant angular error
/// included) is minimised exactly. Rectangle (shape) edges are left out of both steps.
/// Held nodes (choose_gauge anchors, fixed nodes) keep their `seed` values; a component
/// with no held pose and no pose prior holds its first pose's heading (and, without any
/// prior, its position) at the seed. Throws std::invalid_argument for a graph that is
/// not 2-D, std::runtime_error if a linear system cannot be factored.
datasets::Estimate rotation_first_guess(const datasets::Graph& graph,
                                        const datasets::Estimate& seed);
datasets::Estimate rotation_first_guess(const datasets::Graph& graph);

/// The chordal relaxation of the rotations, then the positions given them (Martinec &
/// Pajdla 2007; Carlone, Tron, Daniilidis & Dellaert, ICRA 2015, "Initialization
/// techniques for 3D SLAM"; GTSAM's InitializePose3): (1) rotations, by linear least
/// squares over unconstrained 3×3 matrices,
///   min Σ_ij κ_ij ‖R_j − R_i R_ij‖²_F  (+ Σ κ ‖R_i − R_z‖²_F over pose priors),
/// κ = 3 / tr(Σ_RR) the isotropic rotation information of each edge (Σ = Ω⁻¹), each result
/// projected onto SO(3) (the nearest rotation in the Frobenius norm, by SVD); (2) positions
/// (poses and 3-D points), by linear least squares with the rotations fixed: every 3-D
/// residual's translation part (EDGE_SE3:QUAT in the measurement's frame, pose→point, the
/// priors) is then linear in them, and its Ω-weighted square, cross terms to the constant
/// rotation error included, is minimised exactly. On a noise-free graph both steps are
/// exact, so the guess is the truth (up to the gauge). Held nodes (choose_gauge anchors,
/// fixed nodes) keep their `seed` values; a component with no held pose and no pose prior
/// holds its first pose's rotation (and, without any prior, position). Both systems are
/// sparse (3 unknowns per pose), factored by CHOLMOD's simplicial Cholesky (AMD ordering).
/// In 2-D (the default start there too) the same with unit complex numbers: headings by
/// min Σ κ ‖u_j − R(z_φ) u_i‖² over unconstrained 2-vectors u (κ the heading's marginal
/// information, as rotation_first_guess weighs it), θ = atan2(u_y, u_x), then the positions
/// of rotation_first_guess()'s step (2). No angle is unwrapped, so a wrong integer k on a
/// loop closure cannot happen: on input_M3500b it reaches a chi² of 2054.7 in 5 iterations
/// where rotation-first's start leads to 3906.1 in 28.
/// Throws std::invalid_argument for a graph that is neither 2-D nor 3-D, a 3-D one without an
/// EDGE_SE3:QUAT edge, or a pose whose rotation no chain of relative-pose edges links to a held
/// pose or a pose prior (named, with its line); std::runtime_error if a system cannot be factored.
datasets::Estimate chordal_guess(const datasets::Graph& graph, const datasets::Estimate& seed);
datasets::Estimate chordal_guess(const datasets::Graph& graph);

}  // namespace smap::batch_ls
