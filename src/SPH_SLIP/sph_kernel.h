/* -*- c++ -*- ----------------------------------------------------------
   SPH_SLIP package for LAMMPS: smoothing kernels shared by all styles.

   Each kernel is a struct with the dimensionless shape w(q) and its
   derivative dw/dq on the support q = r/h < KAPPA, so that hot loops can be
   templated on it (no branch per pair). SPHKernel::Kernel wraps the runtime
   choice with the 2D/3D normalisation, for code off the hot path.
------------------------------------------------------------------------- */

#ifndef LMP_SPH_SLIP_KERNEL_H
#define LMP_SPH_SLIP_KERNEL_H

#include <cmath>
#include <cstring>

namespace LAMMPS_NS {
namespace SPHKernel {

  enum Type { QUINTIC = 0, WENDLAND_C2 = 1, WENDLAND_C4 = 2 };

  // quintic spline (Morris, Fox & Zhu 1997), support 3h
  struct Quintic {
    static constexpr double KAPPA = 3.0;
    static double norm(int dim)
    {
      return dim == 2 ? 7.0 / (478.0 * M_PI) : 1.0 / (120.0 * M_PI);
    }
    // branch-free: q is spread over the support, so branches on q < 1 and
    // q < 2 would mispredict in the pair loop
    static inline void eval(double q, double &w, double &dw)
    {
      const double a = 3.0 - q, a2 = a * a, a4 = a2 * a2;
      const double b = q < 2.0 ? 2.0 - q : 0.0, b2 = b * b, b4 = b2 * b2;
      const double c = q < 1.0 ? 1.0 - q : 0.0, c2 = c * c, c4 = c2 * c2;
      w = a4 * a - 6.0 * b4 * b + 15.0 * c4 * c;
      dw = -5.0 * a4 + 30.0 * b4 - 75.0 * c4;
    }
    // dw/dq alone, for the force loop
    static inline double deriv(double q)
    {
      const double a = 3.0 - q, a2 = a * a;
      const double b = q < 2.0 ? 2.0 - q : 0.0, b2 = b * b;
      const double c = q < 1.0 ? 1.0 - q : 0.0, c2 = c * c;
      return -5.0 * a2 * a2 + 30.0 * b2 * b2 - 75.0 * c2 * c2;
    }
  };

  // Wendland C2 (Wendland 1995; 2D/3D form), support 2h
  struct WendlandC2 {
    static constexpr double KAPPA = 2.0;
    static double norm(int dim) { return dim == 2 ? 7.0 / (4.0 * M_PI) : 21.0 / (16.0 * M_PI); }
    static inline void eval(double q, double &w, double &dw)
    {
      const double a = 1.0 - 0.5 * q, a3 = a * a * a;
      w = a3 * a * (2.0 * q + 1.0);
      dw = -5.0 * q * a3;
    }
    static inline double deriv(double q)
    {
      const double a = 1.0 - 0.5 * q;
      return -5.0 * q * a * a * a;
    }
  };

  // Wendland C4, support 2h
  struct WendlandC4 {
    static constexpr double KAPPA = 2.0;
    static double norm(int dim) { return dim == 2 ? 9.0 / (4.0 * M_PI) : 495.0 / (256.0 * M_PI); }
    static inline void eval(double q, double &w, double &dw)
    {
      const double a = 1.0 - 0.5 * q, a2 = a * a, a5 = a2 * a2 * a;
      w = a5 * a * ((35.0 / 12.0) * q * q + 3.0 * q + 1.0);
      dw = -(14.0 / 3.0) * q * (1.0 + 2.5 * q) * a5;
    }
    static inline double deriv(double q)
    {
      const double a = 1.0 - 0.5 * q, a2 = a * a;
      return -(14.0 / 3.0) * q * (1.0 + 2.5 * q) * a2 * a2 * a;
    }
  };

  // name <-> type; returns -1 for an unknown name
  inline int parse(const char *name)
  {
    if (strcmp(name, "quintic") == 0) return QUINTIC;
    if (strcmp(name, "wendland/c2") == 0) return WENDLAND_C2;
    if (strcmp(name, "wendland/c4") == 0) return WENDLAND_C4;
    return -1;
  }
  inline const char *name(int type)
  {
    return type == QUINTIC ? "quintic" : (type == WENDLAND_C2 ? "wendland/c2" : "wendland/c4");
  }
  inline double support(int type) { return type == QUINTIC ? Quintic::KAPPA : WendlandC2::KAPPA; }

  // runtime kernel with dimension and smoothing length: W(r), dW/dr(r)
  class Kernel {
   public:
    Kernel() : type(QUINTIC), dim(2), h(1.0), cut(3.0), wnorm(0.0), dnorm(0.0) {}
    Kernel(int type_, int dim_, double cutoff) { set(type_, dim_, cutoff); }
    void set(int type_, int dim_, double cutoff)
    {
      type = type_;
      dim = dim_;
      cut = cutoff;
      h = cutoff / support(type);
      double n = type == QUINTIC ? Quintic::norm(dim)
                                 : (type == WENDLAND_C2 ? WendlandC2::norm(dim) : WendlandC4::norm(dim));
      wnorm = n / std::pow(h, dim);
      dnorm = wnorm / h;
    }
    // W and dW/dr at distance r (zero beyond the cutoff)
    void eval(double r, double &w, double &dwdr) const
    {
      if (r >= cut) {
        w = dwdr = 0.0;
        return;
      }
      const double q = r / h;
      double ws, dws;
      if (type == QUINTIC) Quintic::eval(q, ws, dws);
      else if (type == WENDLAND_C2) WendlandC2::eval(q, ws, dws);
      else WendlandC4::eval(q, ws, dws);
      w = wnorm * ws;
      dwdr = dnorm * dws;
    }
    double W(double r) const
    {
      double w, d;
      eval(r, w, d);
      return w;
    }
    double dWdr(double r) const
    {
      double w, d;
      eval(r, w, d);
      return d;
    }

    int type, dim;
    double h, cut;      // smoothing length, support radius
    double wnorm;       // normalisation of W: norm(dim)/h^dim
    double dnorm;       // normalisation of dW/dr: wnorm/h
  };

}    // namespace SPHKernel
}    // namespace LAMMPS_NS

#endif
