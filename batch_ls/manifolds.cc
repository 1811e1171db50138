#include "batch_ls/manifolds.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "geometry/angle.h"

namespace smap::batch_ls {

namespace {

using RowMajor76 = Eigen::Matrix<double, 7, 6, Eigen::RowMajor>;
using RowMajor67 = Eigen::Matrix<double, 6, 7, Eigen::RowMajor>;

// q = (x, y, z, w) in memory, Eigen's coefficient order.
using ConstQuaternionMap = Eigen::Map<const Eigen::Quaterniond>;

// Exp(θ) = (sin(a/2) θ/a, cos(a/2)), a = |θ|; below a = 1e-8 the Taylor series
// sin(a/2)/a = 1/2 − a²/48 is exact in double precision.
Eigen::Quaterniond exp_so3(const Eigen::Vector3d& theta) {
  const double a2 = theta.squaredNorm();
  const double a = std::sqrt(a2);
  const double k = a < 1e-8 ? 0.5 - a2 / 48.0 : std::sin(0.5 * a) / a;
  Eigen::Quaterniond q;
  q.vec() = k * theta;
  q.w() = a < 1e-8 ? 1.0 - a2 / 8.0 : std::cos(0.5 * a);
  return q;
}

// Log(q) = 2·atan2(|v|, w)·v/|v| for unit q, after flipping q to w ≥ 0; small |v|:
// 2·atan2(n, w)/n = (2/w)(1 − n²/(3w²)) + O(n⁴).
Eigen::Vector3d log_so3(Eigen::Quaterniond q) {
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const double n2 = q.vec().squaredNorm();
  const double n = std::sqrt(n2);
  const double w = q.w();
  const double k = n < 1e-8 ? 2.0 / w * (1.0 - n2 / (3.0 * w * w)) : 2.0 * std::atan2(n, w) / n;
  return k * q.vec();
}

// M(q) = ∂(q ⊗ (v, 0))/∂v, rows (qx, qy, qz, qw).
Eigen::Matrix<double, 4, 3> quaternion_tangent(const double* q) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  Eigen::Matrix<double, 4, 3> M;
  M << w, -z, y,  //
      z, w, -x,   //
      -y, x, w,   //
      -x, -y, -z;
  return M;
}

}  // namespace

bool Pose2Manifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  x_plus_delta[0] = x[0] + delta[0];
  x_plus_delta[1] = x[1] + delta[1];
  x_plus_delta[2] = geometry::wrap_angle(x[2] + delta[2]);
  return true;
}

bool Pose2Manifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix3d>(jacobian).setIdentity();
  return true;
}

bool Pose2Manifold::RightMultiplyByPlusJacobian(const double* /*x*/, int num_rows,
                                                const double* ambient_matrix,
                                                double* tangent_matrix) const {
  std::copy(ambient_matrix, ambient_matrix + 3 * num_rows, tangent_matrix);
  return true;
}

bool Pose2Manifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  y_minus_x[0] = y[0] - x[0];
  y_minus_x[1] = y[1] - x[1];
  y_minus_x[2] = geometry::wrap_angle(y[2] - x[2]);
  return true;
}

bool Pose2Manifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix3d>(jacobian).setIdentity();
  return true;
}

bool Pose3Manifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  for (int k = 0; k < 3; ++k) x_plus_delta[k] = x[k] + delta[k];
  const Eigen::Quaterniond q =
      ConstQuaternionMap(x + 3) * exp_so3(Eigen::Vector3d(delta[3], delta[4], delta[5]));
  // Renormalise: the product of two unit quaternions drifts by rounding only, but the
  // drift would accumulate over hundreds of iterations.
  Eigen::Map<Eigen::Quaterniond>(x_plus_delta + 3) = q.normalized();
  return true;
}

bool Pose3Manifold::PlusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<RowMajor76> J(jacobian);
  J.setZero();
  J.topLeftCorner<3, 3>().setIdentity();
  J.bottomRightCorner<4, 3>() = 0.5 * quaternion_tangent(x + 3);
  return true;
}

bool Pose3Manifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  for (int k = 0; k < 3; ++k) y_minus_x[k] = y[k] - x[k];
  const Eigen::Vector3d theta =
      log_so3(ConstQuaternionMap(x + 3).conjugate() * ConstQuaternionMap(y + 3));
  for (int k = 0; k < 3; ++k) y_minus_x[3 + k] = theta[k];
  return true;
}

bool Pose3Manifold::MinusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<RowMajor67> J(jacobian);
  J.setZero();
  J.topLeftCorner<3, 3>().setIdentity();
  J.bottomRightCorner<3, 4>() = 2.0 * quaternion_tangent(x + 3).transpose();
  return true;
}

}  // namespace smap::batch_ls
