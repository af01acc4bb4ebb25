// CubicSpline: the natural cubic spline that turns the sparse path and width samples into smooth curves (§3.1).
#pragma once

#include <vector>

namespace flame::model {

/// Natural cubic spline through (x_i, y_i) with strictly increasing x; constant beyond the end
/// knots so that the warp never extrapolates a path or width past what was measured.
class CubicSpline {
 public:
  CubicSpline() = default;
  CubicSpline(std::vector<double> x, std::vector<double> y);
  double operator()(double x) const;

 private:
  std::vector<double> x_, y_, m_;  // m_: second derivatives at the knots
};

}  // namespace flame::model
