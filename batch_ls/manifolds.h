// The Ceres manifolds of the node parameter blocks: 2-D poses with the heading kept
// wrapped, and 3-D poses as translation + unit quaternion perturbed on the right, so that
// the Jacobians of geometry/ (additive (x, y, φ) in 2-D, right tangent in 3-D) are the
// tangent-space Jacobians Ceres works with.
#pragma once

#include <ceres/manifold.h>

#include <Eigen/Core>

namespace smap::batch_ls {

/// The 2-D pose block (x, y, φ), the paper's additive spatial variables (§2.1), with the
/// heading kept in (−π, π]:
///   x ⊞ δ = (x + δx, y + δy, wrap(φ + δφ)),   y ⊟ x = (y_x − x_x, y_y − x_y, wrap(φ_y − φ_x)).
/// The tangent coordinates are the parameters themselves, so PlusJacobian = MinusJacobian
/// = I and the Jacobians of geometry/pose2.h are the tangent Jacobians unchanged. Wrapping
/// on Plus keeps every iterate a valid (wrapped) pose: the estimate is written back as it
/// is, and sin/cos never see large arguments. Precondition for the identities
/// x ⊞ 0 = x: φ of x already wrapped (the problem wraps the initial values).
class Pose2Manifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 3; }
  int TangentSize() const override { return 3; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool RightMultiplyByPlusJacobian(const double* x, int num_rows, const double* ambient_matrix,
                                   double* tangent_matrix) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

/// The 3-D pose block [t; q] = (x, y, z, qx, qy, qz, qw) (g2o's VERTEX_SE3:QUAT order, q
/// unit) with the right perturbation of geometry/pose3.h on the rotation and an additive
/// one on the translation:
///   X ⊞ δ = (t + δt, q ⊗ Exp(δθ)),   Y ⊟ X = (t_Y − t_X, Log(q_X⁻¹ ⊗ q_Y)),
/// δ = (δt, δθ), Exp(θ) = (sin(|θ|/2) θ/|θ|, cos(|θ|/2)) — the full-angle right tangent
/// R = R_X·Exp(δθ) (not Ceres' left, half-angle quaternion manifold). At δ = 0:
///   PlusJacobian  = diag(I₃, ½·M(q)),  MinusJacobian = diag(I₃, 2·M(q)ᵀ),
///   M(q) = ∂(q ⊗ (v, 0))/∂v = [[w, −z, y], [z, w, −x], [−y, x, w], [−x, −y, −z]],
/// and M(q)ᵀM(q) = I₃ for unit q. Log is taken with the sign of q_X⁻¹ ⊗ q_Y chosen so that
/// w ≥ 0, i.e. the rotation angle in [0, π] (the SO(3) logarithm): X ⊞ (Y ⊟ X) is Y's
/// rotation, with Y's quaternion itself when q_X·q_Y ≥ 0 and its negative otherwise.
class Pose3Manifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 6; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

/// M(q) = ∂(q ⊗ (v, 0))/∂v for q = (x, y, z, w) in memory: the rotation block of
/// Pose3Manifold's PlusJacobian is ½·M(q).
inline Eigen::Matrix<double, 4, 3> quaternion_tangent(const double* q) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  Eigen::Matrix<double, 4, 3> M;
  M << w, -z, y,  //
      z, w, -x,   //
      -y, x, w,   //
      -x, -y, -z;
  return M;
}

/// The rotation block 2·M(q)ᵀ of Pose3Manifold's MinusJacobian: a Jacobian J w.r.t. the
/// tangent δθ becomes J·2M(q)ᵀ w.r.t. the four quaternion numbers, and Ceres' product with
/// the PlusJacobian block ½M(q) gives J back (M(q)ᵀM(q) = I₃ for unit q).
inline Eigen::Matrix<double, 3, 4> pose3_rotation_minus_jacobian(const double* q) {
  return 2.0 * quaternion_tangent(q).transpose();
}

}  // namespace smap::batch_ls
