#include "datasets/information.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

#include "geometry/pose2.h"

namespace smap::datasets {

Information from_upper_triangle(const double* upper, int n) {
  Information omega(n, n);
  int k = 0;
  for (int r = 0; r < n; ++r) {
    for (int c = r; c < n; ++c) {
      omega(r, c) = upper[k];
      omega(c, r) = upper[k];
      ++k;
    }
  }
  return omega;
}

Information from_sqrt_upper_triangle(const double* upper, int n) {
  Information R = Information::Zero(n, n);
  int k = 0;
  for (int r = 0; r < n; ++r) {
    for (int c = r; c < n; ++c) R(r, c) = upper[k++];
  }
  Information omega = R.transpose() * R;
  // RᵀR is symmetric in exact arithmetic; make it so in floating point too.
  for (int r = 0; r < n; ++r) {
    for (int c = r + 1; c < n; ++c) omega(c, r) = omega(r, c);
  }
  return omega;
}

bool is_positive_definite(const Information& omega) {
  if (omega.rows() == 0) return false;
  const Eigen::LLT<Information> llt(omega);
  return llt.info() == Eigen::Success;
}

double smallest_eigenvalue(const Information& omega) {
  const Eigen::SelfAdjointEigenSolver<Information> solver(omega, Eigen::EigenvaluesOnly);
  return solver.eigenvalues().minCoeff();
}

Information block_diagonal(const Information& omega, int split) {
  const int n = static_cast<int>(omega.rows());
  Information out = Information::Zero(n, n);
  out.topLeftCorner(split, split) = omega.topLeftCorner(split, split);
  out.bottomRightCorner(n - split, n - split) = omega.bottomRightCorner(n - split, n - split);
  return out;
}

namespace {

Eigen::Matrix3d pose_frame_matrix2(double z_phi) {
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D.topLeftCorner<2, 2>() = geometry::rotation2(z_phi);
  return D;
}

Information symmetrised(const Information& m) { return 0.5 * (m + m.transpose()); }

}  // namespace

Information pose_frame_to_g2o_information2(const Information& omega, double z_phi) {
  const Eigen::Matrix3d D = pose_frame_matrix2(z_phi);
  return symmetrised(D.transpose() * omega * D);
}

Information g2o_to_pose_frame_information2(const Information& omega_g2o, double z_phi) {
  const Eigen::Matrix3d D = pose_frame_matrix2(z_phi);
  return symmetrised(D * omega_g2o * D.transpose());
}

Eigen::Quaterniond quaternion_from_rpy(double roll, double pitch, double yaw) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
}

Eigen::Vector3d rpy_from_rotation(const Eigen::Matrix3d& R) {
  // R = Rz(y)·Ry(p)·Rx(r): R(2,0) = −sin p, R(2,1) = cos p sin r, R(2,2) = cos p cos r,
  // R(1,0) = sin y cos p, R(0,0) = cos y cos p.
  const double pitch = std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0)));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw};
}

Eigen::Matrix3d rpy_from_body_rate_jacobian(double roll, double pitch) {
  const double sr = std::sin(roll);
  const double cr = std::cos(roll);
  const double cp = std::cos(pitch);
  const double tp = std::tan(pitch);
  Eigen::Matrix3d J;
  J << 1.0, sr * tp, cr * tp,  //
      0.0, cr, -sr,            //
      0.0, sr / cp, cr / cp;
  return J;
}

Information isam_to_g2o_information3(const Information& omega, double roll, double pitch,
                                     double yaw) {
  Eigen::Matrix<double, 6, 6> D = Eigen::Matrix<double, 6, 6>::Zero();
  D.topLeftCorner<3, 3>() = quaternion_from_rpy(roll, pitch, yaw).toRotationMatrix();
  D.bottomRightCorner<3, 3>() = 2.0 * rpy_from_body_rate_jacobian(roll, pitch);
  return symmetrised(D.transpose() * omega * D);
}

}  // namespace smap::datasets
