/* -*- c++ -*- ----------------------------------------------------------
   SPH_SLIP package: geometry of an ellipse (x/a)^2 + (y/b)^2 = 1 in its
   own frame, shared by fix rigid/ellipse and create_ellipse_band
------------------------------------------------------------------------- */

#ifndef LMP_SPH_SLIP_ELLIPSE_H
#define LMP_SPH_SLIP_ELLIPSE_H

#include <cmath>

namespace SPHEllipse {

// nearest point (gx, gy) on the ellipse to (px, py): bisection on the
// Lagrange multiplier t in (-min(a,b)^2, 0] for an inside point (robust),
// t > 0 outside
inline void nearest_point(double a, double b, double px, double py, double &gx, double &gy)
{
  // work with a >= b and in the first quadrant, map back at the end
  const int swap = b > a;
  double A = swap ? b : a, B = swap ? a : b;
  double x = fabs(swap ? py : px), y = fabs(swap ? px : py);
  double ex, ey;
  if (y < 1e-14 * B) {
    const double lim = (A * A - B * B) / A;
    if (x < lim) {
      ex = A * A * x / (A * A - B * B);
      ey = B * sqrt(fmax(0.0, 1.0 - (ex / A) * (ex / A)));
    } else
      ex = A, ey = 0.0;
  } else {
    double lo = -B * B + 1e-14 * B * B, hi = 0.0;
    auto F = [&](double t) {
      const double u = A * x / (t + A * A), v = B * y / (t + B * B);
      return u * u + v * v - 1.0;
    };
    if (F(hi) > 0.0) {    // outside point: the root is at t > 0
      lo = 0.0;
      hi = (A + sqrt(x * x + y * y)) * (A + sqrt(x * x + y * y));
    }
    for (int it = 0; it < 100; it++) {
      const double mid = 0.5 * (lo + hi);
      if (F(mid) > 0.0) lo = mid;
      else hi = mid;
    }
    const double t = 0.5 * (lo + hi);
    ex = A * A * x / (t + A * A);
    ey = B * B * y / (t + B * B);
  }
  ex = copysign(ex, swap ? py : px);
  ey = copysign(ey, swap ? px : py);
  gx = swap ? ey : ex;
  gy = swap ? ex : ey;
}

// curvature at the surface point (x, y): 1 / (a^2 b^2 (x^2/a^4 + y^2/b^4)^(3/2))
inline double curvature(double a, double b, double x, double y)
{
  const double q = x * x / (a * a * a * a) + y * y / (b * b * b * b);
  return 1.0 / (a * a * b * b * q * sqrt(q));
}

}    // namespace SPHEllipse

#endif
