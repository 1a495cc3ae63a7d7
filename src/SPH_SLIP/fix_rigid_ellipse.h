/* -*- c++ -*- ----------------------------------------------------------
   SPH_SLIP package for LAMMPS
   fix rigid/ellipse: a freely moving rigid 2D elliptical cylinder made of a
   band of boundary particles. Mass and inertia from the continuum ellipse;
   force and torque from the fluid forces on its particles; 2D Newton-Euler
   in step with the kick-drift-kick of fix sph/tvf; particles placed from
   body-frame coordinates; short-range repulsion from plane walls. It is the
   SPHSurface of its fix sph/slip (analytic normal, nearest point, depth,
   surface velocity and acceleration).
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(rigid/ellipse,FixRigidEllipse);
// clang-format on
#else

#ifndef LMP_FIX_RIGID_ELLIPSE_H
#define LMP_FIX_RIGID_ELLIPSE_H

#include "fix.h"
#include "sph_contact.h"
#include "sph_surface.h"

#include <vector>

namespace LAMMPS_NS {

class FixSPHTVF;
class FixSPHSlip;
class PairSPHTVF;

class FixRigidEllipse : public Fix, public SPHSurface {
 public:
  FixRigidEllipse(class LAMMPS *, int, char **);
  ~FixRigidEllipse() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void initial_integrate(int) override;
  void post_force(int) override;
  void final_integrate() override;
  void reset_dt() override;
  double compute_vector(int) override;
  void end_of_step() override;

  void surface_point(int, const double *, double *, double *, double &, double *, double *) override;
  double spin() const override { return omega; }
  double curvature(int) const override;
  // its body-wall contact state, for pair sph/tvf
  SPHContact *contact_state() { return &contact; }

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  double memory_usage() override;

 protected:
  double a, b, rho_s, mass, inertia, eta_fluid;
  double xc[2], theta;      // centre (unwrapped) and orientation (unwrapped)
  double vc[2], omega;      // velocity and angular velocity
  double fsum[2], tsum;     // fluid force and torque, last step
  double fwall[2], twall;   // wall repulsion force and torque, last step
  double fext[2];           // constant external force (keyword force)
  double acc[2], alpha;     // accelerations, last step (for a_G)
  int bodyforce;
  double cm_given, eps, drep, umax_given, cm;
  int repulsion_on, repulsion_active;
  int wallsph_on, wallsph_active;    // body-wall SPH contact (METHOD 4.1)
  SPHContact contact;
  double gap[2];            // gap to the first two walls
  double gapmin;            // smallest gap to any plane wall
  double spacing;           // lattice spacing of the body's particles
  int check_every;          // health check interval (fix sph/tvf's keyword check; 0 = off)
  double warned_overlap;    // last reported overlap depth / count of fluid inside
  double warned_inside;
  bigint fluid_inside(double &deepest);
  double dtv, dtf;
  int body_set;             // body-frame arrays are filled
  bigint nbody;             // body atoms when the body frame was set
  int start_checked;        // the fluid-inside check of the first setup ran
  double cmd_state[3];      // xc, yc, theta as the command gave them
  int restored;             // state read from a restart file: keep acc/alpha at setup
  int torque_correction;    // remove the Laplacian-form torque eta * circulation
  double tcorr, perimeter;
  PairSPHTVF *pair;
  double **body;            // per atom: body-frame r' (2), nearest point G' (2), normal n' (2), depth

  FixSPHTVF *hub;
  FixSPHSlip *slipfix;
  struct Wall {
    double point[3], normal[3];
  };
  std::vector<Wall> walls;

  void set_body_coords();
  void place_particles();
  void wall_repulsion();
};

}    // namespace LAMMPS_NS

#endif
#endif
