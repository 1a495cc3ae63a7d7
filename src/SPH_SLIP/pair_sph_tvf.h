/* -*- c++ -*- ----------------------------------------------------------
   SPH_SLIP package for LAMMPS
   Weakly compressible SPH with the transport-velocity formulation
   (Adami, Hu & Adams 2013): pressure, viscous and A-term forces, the
   continuity equation and the background-pressure force for the transport
   velocity. Fluid atoms are those of the fix sph/tvf group; all other atoms
   are boundary particles whose density and viscous velocity are set by the
   boundary fixes (fix sph/slip).
------------------------------------------------------------------------- */

#ifdef PAIR_CLASS
// clang-format off
PairStyle(sph/tvf,PairSPHTVF);
// clang-format on
#else

#ifndef LMP_PAIR_SPH_TVF_H
#define LMP_PAIR_SPH_TVF_H

#include "pair.h"
#include "sph_eos.h"
#include "sph_kernel.h"

namespace LAMMPS_NS {

class FixSPHTVF;

class PairSPHTVF : public Pair {
 public:
  PairSPHTVF(class LAMMPS *);
  ~PairSPHTVF() override;
  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  int pack_reverse_comm(int, int, double *) override;
  void unpack_reverse_comm(int, int *, double *) override;
  void *extract(const char *, int &) override;
  double memory_usage() override;

  // density by summation rho_i = sum_j m_j W_ij over fluid and boundary
  // neighbours, assigned to the fluid atoms (the fix sph/tvf calls it)
  void density_summation();

  // settings read by the other SPH_SLIP styles
  SPHKernel::Kernel kernel;
  SPHSlip::EOS eos;
  double pb;          // background pressure of the transport velocity
  double delta;       // density diffusion coefficient (delta-SPH), 0 = off
  double cut_global;
  double max_viscosity() const;
  double **bgforce;    // background-pressure force per atom (local+ghost)

 protected:
  int kernel_type;
  double **eta;        // dynamic viscosity per type pair (mixed: harmonic mean)
  int nmax;
  double *rhosum;
  int comm_mode;
  FixSPHTVF *fix_tvf;

  // per-atom values the pair loop reads, gathered once per step
  struct AtomData {
    double x[3];
    double vvisc[3];    // velocity in the viscous force (artificial on boundary)
    double vcont[3];    // velocity in the continuity equation
    double rv[3];       // rho v  (A = rho v (v~ - v); zero on boundary)
    double dvt[3];      // v~ - v
    double rho, p, vol, volsq;
    int fluid;
  };
  AtomData *adata;

  void allocate();
  void grow(int);
  template <class K, int NEWTON> void eval(int, int);
  template <class K> void eval_density();
};

}    // namespace LAMMPS_NS

#endif
#endif
