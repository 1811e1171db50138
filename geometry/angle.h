// Angle wrapping for the additive (x, y, φ) parameters of the paper's §3.2.
#pragma once

#include <cmath>

namespace smap::geometry {

/// π as a scalar of type T.
template <typename T>
constexpr T kPi = T(3.14159265358979323846264338327950288);

/// Wraps an angle to (−π, π]: wrap(a) = a − 2π·ceil((a − π) / 2π).
///
/// The derivative is 1 everywhere (ceil is piecewise constant), so the same code
/// serves doubles and ceres::Jet. Exact for the representable multiples of 2π that
/// the ceil removes; for |a| ≤ π the input is returned unchanged (a = −π maps to π).
template <typename T>
T wrap_angle(const T& a) {
  using std::ceil;
  if (a <= T(kPi<double>) && a > T(-kPi<double>)) return a;
  const double two_pi = 2.0 * kPi<double>;
  return a - T(two_pi) * ceil((a - T(kPi<double>)) / T(two_pi));
}

}  // namespace smap::geometry
