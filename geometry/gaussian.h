// Gaussian propagation of the paper's §3.1 — linear (eqs. 5–7), first order (eqs. 8–9) and
// second order (§3.1.2) — with the Mahalanobis distance, chi-square quantiles and gates, and
// confidence ellipses (2-D) and ellipsoids (3-D) used to read and draw the map.
//
// Header-only: Eigen and Boost.Math. The derivatives are the caller's (the pose algebra's
// analytic J1, J2, J, or closed-form Hessians); geometry/propagate_autodiff.h computes them
// with Ceres autodiff instead.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <array>
#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <stdexcept>
#include <string>

namespace smap::geometry {

/// The first two moments of a random N-vector: mean x̂ and covariance C(x) [paper eq. 1].
template <int N>
struct Gaussian {
  Eigen::Matrix<double, N, 1> mean;
  Eigen::Matrix<double, N, N> covariance;
};

/// Linear relationship y = M x + b [paper §3.1.1]:
///   ŷ = M x̂ + b        [paper eq. 5]
///   C(y) = M C(x) Mᵀ   [paper eq. 6]
/// Exact for any distribution of x; y is Gaussian if x is.
template <int R, int N>
Gaussian<R> propagate_linear(const Eigen::Matrix<double, R, N>& M,
                             const Eigen::Matrix<double, R, 1>& b, const Gaussian<N>& x) {
  return Gaussian<R>{M * x.mean + b, M * x.covariance * M.transpose()};
}

/// Cross covariance of y = M x + b (or of its first-order estimate, M = F_x) with another
/// relationship z, from C(x, z) [paper eqs. 7, 9]:
///   C(y, z) = M C(x, z);   C(z, y) = C(y, z)ᵀ = C(z, x) Mᵀ.
template <int R, int N, int K>
Eigen::Matrix<double, R, K> propagate_cross_covariance(const Eigen::Matrix<double, R, N>& M,
                                                       const Eigen::Matrix<double, N, K>& C_xz) {
  return M * C_xz;
}

/// y = f(x) to first order about x̂: the value f(x̂) and the Jacobian F_x = ∂f/∂x at x̂.
template <int M, int N>
struct Linearization {
  Eigen::Matrix<double, M, 1> value;
  Eigen::Matrix<double, M, N> jacobian;
};

/// First-order propagation through a non-linear y = f(x) [paper §3.1.2]:
///   ŷ ≈ f(x̂)                [paper eq. 8]
///   C(y) ≈ F_x C(x) F_xᵀ    [paper eq. 9]
/// (the cross covariances follow from propagate_cross_covariance with M = F_x).
template <int M, int N>
Gaussian<M> propagate_first_order(const Linearization<M, N>& f,
                                  const Eigen::Matrix<double, N, N>& C) {
  return Gaussian<M>{f.value, f.jacobian * C * f.jacobian.transpose()};
}

/// y = f(x) to second order about x̂: value, Jacobian F_x and one Hessian per output,
/// H_i = ∂²f_i/∂x∂xᵀ at x̂ (the paper's F_xx, a "3-dimensional matrix").
template <int M, int N>
struct QuadraticExpansion {
  Eigen::Matrix<double, M, 1> value;
  Eigen::Matrix<double, M, N> jacobian;
  std::array<Eigen::Matrix<double, N, N>, M> hessians;
};

/// Second-order propagation through y = f(x) for Gaussian x [paper §3.1.2]:
///   ŷ_i ≈ f_i(x̂) + ½ tr(H_i C)                                 (paper: f(x̂) + ½ F_xx C(x))
///   C(y)_ij ≈ (F_x C F_xᵀ)_ij + ½ tr(H_i C H_j C).
/// The covariance is that of y ≈ f(x̂) + F x̃ + ½ q, q_i = x̃ᵀ H_i x̃, with x̃ ~ N(0, C): the
/// third moments of x̃ vanish and Cov(q_i, q_j) = 2 tr(H_i C H_j C) (Isserlis). The paper
/// prints C(y) ≈ F C Fᵀ − ¼ F_xx C Cᵀ F_xxᵀ instead; that keeps only the −E[½q] E[½q]ᵀ part of
/// Cov(½q) and can even shrink the first-order covariance (tests/geometry/gaussian_test.cc
/// compares both with Monte Carlo). The Hessians are symmetrised first: only their symmetric
/// part enters the quadratic form x̃ᵀ H_i x̃.
template <int M, int N>
Gaussian<M> propagate_second_order(const QuadraticExpansion<M, N>& f,
                                   const Eigen::Matrix<double, N, N>& C) {
  using MatN = Eigen::Matrix<double, N, N>;
  std::array<MatN, M> HC;
  Gaussian<M> y{f.value, f.jacobian * C * f.jacobian.transpose()};
  for (int i = 0; i < M; ++i) {
    const MatN H = 0.5 * (f.hessians[i] + f.hessians[i].transpose());
    HC[i] = H * C;
    y.mean(i) += 0.5 * HC[i].trace();
  }
  for (int i = 0; i < M; ++i) {
    for (int j = 0; j <= i; ++j) {
      // tr(A B) = Σ_kl A_kl B_lk: no product matrix needed.
      const double term = 0.5 * (HC[i].array() * HC[j].transpose().array()).sum();
      y.covariance(i, j) += term;
      if (j != i) y.covariance(j, i) += term;
    }
  }
  return y;
}

/// Squared Mahalanobis distance d² = rᵀ C⁻¹ r of a deviation r under covariance C (e.g. an
/// innovation and its covariance S = H P Hᵀ + R, [paper §4.2]). Solved by Cholesky, never
/// by inverting C. Throws std::invalid_argument when C is not positive definite.
template <typename DerivedR, typename DerivedC>
double mahalanobis_squared(const Eigen::MatrixBase<DerivedR>& r,
                           const Eigen::MatrixBase<DerivedC>& C) {
  if (C.rows() != C.cols() || C.rows() != r.size()) {
    throw std::invalid_argument("mahalanobis_squared: covariance is " + std::to_string(C.rows()) +
                                "x" + std::to_string(C.cols()) + " for a deviation of size " +
                                std::to_string(r.size()));
  }
  const Eigen::LLT<Eigen::Matrix<double, DerivedC::RowsAtCompileTime, DerivedC::ColsAtCompileTime>>
      llt(C.eval());
  if (llt.info() != Eigen::Success) {
    throw std::invalid_argument("mahalanobis_squared: covariance is not positive definite");
  }
  return r.dot(llt.solve(r.eval()));
}

/// The p-quantile of the chi-square distribution with `dof` degrees of freedom: the d² below
/// which a Gaussian deviation of dimension dof falls with probability p (Boost.Math).
/// Throws std::invalid_argument unless 0 < p < 1 and dof ≥ 1.
inline double chi_square_quantile(double p, int dof) {
  if (!(p > 0.0 && p < 1.0)) {
    throw std::invalid_argument("chi_square_quantile: probability " + std::to_string(p) +
                                " is not in (0, 1)");
  }
  if (dof < 1) {
    throw std::invalid_argument("chi_square_quantile: " + std::to_string(dof) +
                                " degrees of freedom");
  }
  return boost::math::quantile(boost::math::chi_squared_distribution<double>(dof), p);
}

/// P(χ²_dof ≤ d2): the probability mass inside the Mahalanobis distance d² (Boost.Math),
/// e.g. to test the consistency of an estimate's covariance. Throws std::invalid_argument
/// unless d2 ≥ 0 and dof ≥ 1.
inline double chi_square_cdf(double d2, int dof) {
  if (!(d2 >= 0.0)) {
    throw std::invalid_argument("chi_square_cdf: distance " + std::to_string(d2) + " is negative");
  }
  if (dof < 1) {
    throw std::invalid_argument("chi_square_cdf: " + std::to_string(dof) + " degrees of freedom");
  }
  return boost::math::cdf(boost::math::chi_squared_distribution<double>(dof), d2);
}

/// Outcome of a chi-square gate on one deviation.
struct GateResult {
  double distance_squared = 0.0;  ///< d² = rᵀ C⁻¹ r
  double threshold = 0.0;         ///< χ²_dim(r)(p)
  bool accepted = false;          ///< d² ≤ threshold
};

/// Chi-square gate: accepts the deviation r (dimension n) under covariance C when
/// d² = rᵀ C⁻¹ r ≤ χ²_n(p), i.e. when r lies inside the p-probability region of N(0, C).
template <typename DerivedR, typename DerivedC>
GateResult chi_square_gate(const Eigen::MatrixBase<DerivedR>& r,
                           const Eigen::MatrixBase<DerivedC>& C, double p) {
  GateResult gate;
  gate.distance_squared = mahalanobis_squared(r, C);
  gate.threshold = chi_square_quantile(p, static_cast<int>(r.size()));
  gate.accepted = gate.distance_squared <= gate.threshold;
  return gate;
}

/// The region {x : xᵀ C⁻¹ x ≤ χ²₂(p)} of a 2-D Gaussian (about its mean), which holds
/// probability p. The paper draws its position uncertainties this way (at p = 0.999).
struct ConfidenceEllipse {
  double semi_major = 0.0;   ///< sqrt(χ²₂(p) λ_max), metres for a position
  double semi_minor = 0.0;   ///< sqrt(χ²₂(p) λ_min)
  double orientation = 0.0;  ///< angle of the major axis from the x axis, in (−π/2, π/2]
};

/// Confidence ellipse of a 2-D covariance C = [[a, b], [b, c]] for probability p, in closed
/// form: λ = (a + c)/2 ± sqrt(((a − c)/2)² + b²), major axis at ½ atan2(2b, a − c).
/// A singular C (e.g. a pose held fixed) gives zero axes. Throws std::invalid_argument when C
/// is not symmetric positive semidefinite (to rounding).
inline ConfidenceEllipse confidence_ellipse(const Eigen::Matrix2d& C, double p) {
  const double a = C(0, 0);
  const double b = 0.5 * (C(0, 1) + C(1, 0));
  const double c = C(1, 1);
  const double scale = std::abs(a) + std::abs(c) + std::abs(b);
  if (std::abs(C(0, 1) - C(1, 0)) > 1e-12 * scale) {
    throw std::invalid_argument("confidence_ellipse: covariance is not symmetric");
  }
  const double half_sum = 0.5 * (a + c);
  const double radius = std::hypot(0.5 * (a - c), b);
  const double lambda_max = half_sum + radius;
  double lambda_min = half_sum - radius;
  if (lambda_min < -1e-12 * scale || !std::isfinite(lambda_max)) {
    throw std::invalid_argument("confidence_ellipse: covariance is not positive semidefinite");
  }
  lambda_min = std::max(lambda_min, 0.0);
  const double k2 = chi_square_quantile(p, 2);
  ConfidenceEllipse ellipse;
  ellipse.semi_major = std::sqrt(k2 * lambda_max);
  ellipse.semi_minor = std::sqrt(k2 * lambda_min);
  ellipse.orientation = 0.5 * std::atan2(2.0 * b, a - c);
  return ellipse;
}

/// The region {x : xᵀ C⁻¹ x ≤ χ²₃(p)} of a 3-D Gaussian, which holds probability p.
struct ConfidenceEllipsoid {
  /// sqrt(χ²₃(p) λ_k), largest first.
  Eigen::Vector3d semi_axes = Eigen::Vector3d::Zero();
  /// Column k is the unit direction of semi-axis k; the columns form a rotation (det = +1).
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
};

/// Confidence ellipsoid of a 3-D covariance for probability p, from its eigen-decomposition.
/// Throws std::invalid_argument when C is not symmetric positive semidefinite (to rounding).
inline ConfidenceEllipsoid confidence_ellipsoid(const Eigen::Matrix3d& C, double p) {
  const double scale = C.cwiseAbs().maxCoeff();
  if ((C - C.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) {
    throw std::invalid_argument("confidence_ellipsoid: covariance is not symmetric");
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(0.5 * (C + C.transpose()));
  if (eigen.info() != Eigen::Success || eigen.eigenvalues()(0) < -1e-12 * scale) {
    throw std::invalid_argument("confidence_ellipsoid: covariance is not positive semidefinite");
  }
  const double k2 = chi_square_quantile(p, 3);
  ConfidenceEllipsoid ellipsoid;
  // Eigen sorts the eigenvalues in increasing order: reverse them to put the largest first.
  for (int k = 0; k < 3; ++k) {
    ellipsoid.semi_axes(k) = std::sqrt(k2 * std::max(eigen.eigenvalues()(2 - k), 0.0));
    ellipsoid.axes.col(k) = eigen.eigenvectors().col(2 - k);
  }
  if (ellipsoid.axes.determinant() < 0.0) ellipsoid.axes.col(2) *= -1.0;
  return ellipsoid;
}

}  // namespace smap::geometry
