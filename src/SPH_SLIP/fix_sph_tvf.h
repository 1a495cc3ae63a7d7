/* -*- c++ -*- ----------------------------------------------------------
   SPH_SLIP package for LAMMPS
   fix sph/tvf: kick-drift-kick integrator of the transport-velocity
   formulation, density reset by summation, automatic time step. It is the
   hub of the package: it owns the per-atom auxiliary velocity (transport
   velocity on fluid atoms, artificial slip velocity on boundary atoms),
   drives the boundary fixes before the force and sends one fused ghost
   update per step.
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(sph/tvf,FixSPHTVF);
// clang-format on
#else

#ifndef LMP_FIX_SPH_TVF_H
#define LMP_FIX_SPH_TVF_H

#include "fix.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

class PairSPHTVF;
class FixSPHSlip;

class FixSPHTVF : public Fix {
 public:
  // the fluid's density field at a check: a single atom's largest deviation
  // can be an outlier of particle disorder while the field is weakly
  // compressible, so the check reports the rms and the share above the limit
  struct DensityStats {
    double rms;        // sqrt(mean (rho/rho0 - 1)^2) over the fluid
    bigint above;      // fluid atoms with |rho/rho0 - 1| > check limit
    bigint nfluid;
  };
  // the package's hub: the one fix sph/tvf of the input, found by the styles
  // that need it in their init(); an error naming who asks if there is none
  // or more than one
  static FixSPHTVF *find(class LAMMPS *lmp, const std::string &who);
  // whether any atom (on any rank) is in both groups given by their bits
  static bool groups_share_atoms(class LAMMPS *lmp, int bits_a, int bits_b);

  FixSPHTVF(class LAMMPS *, int, char **);
  ~FixSPHTVF() override;
  int setmask() override;
  void init() override;
  void setup_pre_force(int) override;
  void setup(int) override;
  void initial_integrate(int) override;
  void pre_force(int) override;
  void final_integrate() override;
  void end_of_step() override;
  // a new LAMMPS list: new boundary pairs, and the pair style prunes it anew
  void setup_post_neighbor() override { post_neighbor(); }
  void post_neighbor() override;
  void min_post_neighbor() override { post_neighbor(); }
  void reset_dt() override;
  double compute_vector(int) override;
  void post_run() override;
  bigint prunes_at_setup = 0;    // the pair's prune count at setup (post_run)

  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  double memory_usage() override;

  // the sums over the fluid neighbours f within the cutoff that fix
  // sph/slip extrapolates from (METHOD section 3), per boundary atom b of
  // the fix sph/slip instances, from the pair style's half list (one pass
  // for all of them, no full list): W, p_f W, (x_b - x_f) W, v_f W,
  // rho_f (x_b - x_f) W. Positions relative to b, so that a ghost image's
  // sums fold onto its owner unchanged. Valid in update_boundary().
  enum { BS_W = 0, BS_P = 1, BS_D = 2, BS_V = 5, BS_R = 8, BS_N = 11 };
  double **bsum;

  double **vaux;     // transport velocity v~ (fluid) / artificial velocity (boundary)
  int transport;     // 1: transport-velocity formulation, 0: advect with v
  double gravity[3];    // body force per unit mass on the fluid
  int reset_steps;   // density summation every N steps (keyword reset; 0: never)
  int reset_every;   // the interval in steps in force (see dt/reference)
  int staged;        // density stepped with v^{n+1/2} before the force (1)
                     // or half-kicked with the last drho/dt (0, default)
  PairSPHTVF *pair;

  // refresh ghost rho and vaux (after a boundary fix changed them)
  void comm_ghosts();

  // the health check (keyword check), shared with the checks of the other
  // styles: interval in steps (0 = off), whether a finding stops the run,
  // when a finding is reported, and how
  int check_interval() const { return check_every; }
  bool check_stops() const { return check_action == 1; }
  // a finding of size value > 0 is reported when it has doubled since the
  // last report (a line per check would bury it), or always when it stops
  bool check_due(double value, double &last) const
  {
    if (!(value > 0.0) || !(check_stops() || value > 2.0 * last)) return false;
    last = value;
    return true;
  }
  // the findings of one check (all ranks): stop with the first, or warn
  void check_report(const std::vector<std::string> &findings);

 protected:
  double **kick;     // per atom: f/m (3), drho/dt, background acceleration (3)
  double dtv, dtf;
  double dtb;        // half of the step the background pressure acts over
  double dtref;           // min(C_ref h/c, C_refv h^2/nu) (init)
  double dt_reference;    // C_ref: shift and reset as for a step <= dtref (0: none)
  double dt_reference_visc;  // C_refv (0: acoustic reference only)
  int dtref_viscous;         // the viscous reference binds
  int visc_reference_given;  // dt/reference/viscous in the command (warn if moot)
  double dt_factor;  // > 0: automatic time step at this fraction of the limit
  double dt_acoustic;  // acoustic limit dt_acoustic * h / c
  double dt_viscous;   // viscous limit dt_viscous * h^2 / nu
  double dt_limits[3];
  int restored;      // kick[] came from a restart file: keep it at setup
  int keep_boundary_rho;             // setup: put back the last step's boundary densities
  std::vector<double> boundary_rho;  // (staged density; see setup_pre_force)
  int vaux_valid;    // vaux holds a transport velocity (not on a fresh start)
  std::vector<FixSPHSlip *> boundaries;
  int boundary_bits;    // the union of their groups
  int bsum_nmax;
  // the listed boundary-fluid pairs (boundary atom, fluid atom) of the
  // half list, collected again after LAMMPS rebuilds it (post_neighbor)
  void boundary_sums();
  void collect_boundaries();
  int check_every;       // health check interval in steps (0: off)
  double check_limit;    // largest accepted |rho/rho0 - 1| of a fluid atom
  int check_action;      // warn or stop
  double warned_rho;     // last reported deviation / crossing count
  // the largest density deviation the checks of this run saw, where and when,
  // and the largest one a warning reported: post_run() reports a larger one
  // (warnings repeat only when a value has doubled)
  double run_dev_max, run_dev_warned, run_dev_where[3];
  bigint run_dev_step;
  DensityStats run_dev_stats;    // the field at the step of run_dev_max
  double warned_cross;

  void save_kick();
  void unstable(int, double drift = 0.0);
  void update_boundaries();
  double auto_timestep();
  double density_deviation(double *where, DensityStats *stats = nullptr);
  std::string density_field(const DensityStats &s) const;
  bigint wall_crossings(double &deepest, std::string &wall);
};

}    // namespace LAMMPS_NS

#endif
#endif
