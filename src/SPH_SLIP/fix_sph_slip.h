/* -*- c++ -*- ----------------------------------------------------------
   SPH_SLIP package for LAMMPS
   fix sph/slip: boundary particles of one solid surface with a Navier slip
   length. Per particle and step: the virtual fluid particle E (Shepard
   averages of its fluid neighbours), the artificial velocity used by pair
   sph/tvf in the viscous force, and pressure/density extrapolated as in the
   generalized wall boundary condition (Adami, Hu & Adams 2012).
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(sph/slip,FixSPHSlip);
// clang-format on
#else

#ifndef LMP_FIX_SPH_SLIP_H
#define LMP_FIX_SPH_SLIP_H

#include "fix.h"
#include "sph_surface.h"

namespace LAMMPS_NS {

class FixSPHTVF;
class PairSPHTVF;

class FixSPHSlip : public Fix, public SPHSurface {
 public:
  FixSPHSlip(class LAMMPS *, int, char **);
  ~FixSPHSlip() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void initial_integrate(int) override;
  double compute_vector(int) override;

  // called by fix sph/tvf before the force: artificial velocity, density
  void update_boundary();
  // the fix sph/tvf of its last init() (nullptr before the first)
  const class FixSPHTVF *hub_fix() const { return hub; }

  // plane wall or cylindrical container geometry (used when no other
  // surface is attached)
  void surface_point(int, const double *, double *, double *, double &, double *, double *) override;
  double curvature(int) const override { return cylinder ? -1.0 / radius : 0.0; }

  // the ID of the fix that describes this surface, or nullptr for a plane
  const char *surface_fix() const { return surface_id; }
  // a plane wall: its point and outward normal (false for other surfaces)
  bool plane(double *p, double *n) const
  {
    if (surface_id || cylinder) return false;
    for (int k = 0; k < 3; k++) p[k] = point[k], n[k] = normal[k];
    return true;
  }

  // mean tangential slip velocity (u_fluid - v_G) . t at the surface, t the
  // counter-clockwise tangent (2D), each particle weighted by the surface
  // length it stands for (slip_weight; last update): times the perimeter,
  // the slip part of the surface circulation. The two sums of this rank,
  // for the caller to reduce with its own values (one reduction per step),
  // and the mean of the reduced sums
  const double *local_slip_sums() const { return slipsum; }
  static double mean_slip(const double *all) { return all[1] > 0.0 ? all[0] / all[1] : 0.0; }
  double slip_weight(double depth, double kappa) const;

  // boundary densities raised to the floor since the last call (all ranks),
  // and the floor in units of rho0 (health check of fix sph/tvf)
  bigint take_bounded();
  static constexpr double RHO_FLOOR = 0.5;
  double warned_bounded;    // the count last reported (FixSPHTVF::check_due)

  double slip;       // slip length L_s (INFINITY = free slip)
  double guard;      // lower bound of d_E in units of the kernel's h (0 = off)
  int traction;      // Navier condition on the traction (1) or on du_t/dn (0, METHOD)

 protected:
  double point[3], normal[3], vwall[3];
  int cylinder;          // a resting cylindrical container (fluid inside, 2D)
  double center[3], radius;
  int moving;
  char *surface_id;
  SPHSurface *surface;
  FixSPHTVF *hub;
  PairSPHTVF *pair;
  double stats[4];    // active, guarded, min d_E, max depth (global, last step)
  double slipsum[2];  // sum of w (u_slip . t) and of w, local, last step
  int warned;
  bigint nbounded;    // boundary densities raised to RHO_FLOOR rho0, local

  void check_geometry();
};

}    // namespace LAMMPS_NS

#endif
#endif
