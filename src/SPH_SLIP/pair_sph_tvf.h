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
#include "sph_cluster.h"
#include "sph_eos.h"
#include "sph_kernel.h"
#include "sph_simd.h"

#include <string>
#include <vector>

namespace LAMMPS_NS {

struct SPHContact;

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

  // continuity equation of the fluid atoms, drho/dt into atom->drho, from
  // the current x, v, rho of owned and ghost atoms. With fix sph/tvf's
  // 'density staged' the fix calls it before the force (the density is
  // stepped with the half-step velocity) and the force loop skips the
  // continuity terms; else (density kicked) the force loop computes them.
  void continuity();
  int staged;    // set by fix sph/tvf in init()

  // settings read by the other SPH_SLIP styles
  SPHKernel::Kernel kernel;
  SPHSlip::EOS eos;
  double pb;          // background pressure of the transport velocity
  double delta;       // density diffusion coefficient (delta-SPH), 0 = off
  double cut_global;
  double max_viscosity() const;
  // a body's fix going away (unfix) drops its contact state, so that a run
  // without init() (run N pre no) cannot reach it
  void forget_contact(SPHContact *c);

  double **bgforce;    // background-pressure force per atom (local+ghost)
  double *lever;       // 2D lever torque of a boundary atom (local+ghost; see lever_torque)

  // 2D, boundary atom i: the torque of its pair forces taken at the pair
  // midpoints minus the torque they exert at x_i (sum of -(x_i - x_j) x F_ij / 2).
  // The viscous pair force is not central, so where it acts matters; taken
  // at the midpoint, as the traction across the surface between the atoms,
  // a free cylinder in shear turns at gamma/2 within 0.4% at R/dx = 5
  // (taken at x_i: 9% slow).
  double lever_torque(int i) const { return lever[i]; }

  // per-atom values the pair loop reads, gathered once per step into one
  // contiguous record per atom (Layout<DIM>), and per-atom accumulators of
  // force, drho/dt (kicked) or lever torque (2D boundary atoms, slot DRHO)
  // and background force, scattered once after the loop. Public for the
  // vectorised kernels (sph_simd_kernel.h).
  template <int DIM> struct Layout {
    static constexpr int X = 0, VVISC = DIM, VCONT = 2 * DIM, RV = 3 * DIM, DVT = 4 * DIM;
    // VOL carries the sign of the atom's role: > 0 fluid, < 0 boundary
    // (one double less per record: the loop is memory-bound)
    static constexpr int RHO = 5 * DIM, P = RHO + 1, VOL = RHO + 2, SIZE = RHO + 3;
    static constexpr int F = 0, DRHO = DIM, FB = DIM + 1, ASIZE = 2 * DIM + 1;
  };
  // the continuity pass's record (x, v, rho, signed volume: > 0 fluid) in
  // the same buffer, which compute() refills after that pass
  template <int DIM> struct CLayout {
    static constexpr int X = 0, V = DIM, RHO = 2 * DIM, VOL = 2 * DIM + 1, SIZE = 2 * DIM + 2;
  };

  // the pair kernel variant (pair_style keyword simd; sph_simd.h): as asked
  // (SPHSimd::AUTO or a variant) and as run
  int simd_request, simd_variant;
  void check_simd(int v, const char *val, const char *via);
  // simd/sum: as asked (-1: not given), and as run (1: ordered, 0: lanes)
  int simd_sum_request, simd_ordered;
  // simd/layout: the staged passes on LAMMPS' half list (0) or on
  // clusters of W atoms (1, sph_cluster.h); as asked (-1: auto) and as run
  int layout_request, layout_clusters;

  // the pairs every pass of this style and fix sph/tvf visit: LAMMPS' half
  // list pruned to cutoff + prune skin, without the boundary-boundary pairs
  // that no pass reads (body-wall contact pairs stay). LAMMPS' list may then
  // have a larger skin and be rebuilt less often; the pruned list is redone
  // after each rebuild and whenever an atom has moved more than half the
  // prune skin since the last pruning (each rank on its own: it covers the
  // pairs of its own list only). Same layout as NeighList.
  struct PairList {
    int inum = 0;
    int *ilist = nullptr, *numneigh = nullptr;
    int **firstneigh = nullptr;
  };
  const PairList &pairs();
  // fix sph/tvf: after LAMMPS built the list (post_neighbor) or at init
  void list_rebuilt();
  // the pairs (b, f) of pairs() with b in the groups bbits and f fluid, in
  // list order, flattened; with newton off only those with b owned (fix
  // sph/tvf's boundary sums). Collected while pruning.
  const std::vector<int> &boundary_pairs(int bbits);
  bigint prune_count;                         // prunings so far (extract "prunes")
  double prune_skin;                          // as run (0: LAMMPS' list as built)

 protected:
  int kernel_type;
  double **eta;        // dynamic viscosity per type pair (mixed: harmonic mean)
  int nmax;
  double *rhosum;
  int comm_mode;
  FixSPHTVF *fix_tvf;
  // body-wall contact (METHOD 4.1): the bodies' contact states (sph_contact.h),
  // found in init_style(); their fixes own and update them
  std::vector<SPHContact *> contact_states;

  // the records and accumulators (Layout<DIM>), with one padding record
  // and accumulator at index nall for the vectorised kernels
  double *adata, *acc;
  // dW/dr / r of every neighbour-list entry, left by continuity() for the
  // force loop of the same step (0: beyond the cutoff or not evaluated)
  double *gcache;
  bigint gcache_max;
  int gcache_valid, gcache_use;
  bigint gcache_step, gcache_build, gcache_prune;    // the step, neighbour build and pruning it belongs to
  // the vectorised kernels' packed list of the pairs with g != 0 (SPHSimd::Args)
  int *simd_cj, *simd_cnum;
  double *simd_cg;
  bigint simd_cmax;
  int simd_cnum_max;

  // prune keyword: -1 auto (0.1 cutoff if the neighbor skin is >= 0.2 cutoff, else none), 0 no
  double prune_request;
  int prune_stale, prune_cbody, prune_cwall, pl_nmax, pl_nall;
  bigint prune_checked, pl_pmax;
  PairList plist;
  int *pl_num, *pl_pairs, *pl_bnear;
  std::vector<int *> pl_first;
  double *pl_x;    // positions at the last pruning (local + ghost)
  void contact_groups(int &bodies, int &walls) const;
  void prune();
  void collect_boundary_pairs(const PairList &, const int *near);
  std::vector<int> bf_pairs;
  int bf_bits, bf_stale;

  // the cluster layout: rebuilt with LAMMPS' list, its dW/dr / r valid for
  // the force loop of the step of the continuity pass or density summation
  SPHCluster::Clusters clusters;
  bigint cl_ncalls, cl_builds, cl_g_step, cl_g_build;
  int cl_nall, cl_g_valid, cl_stale;
  int cl_sparse;    // this build's atoms span too large a grid for the clusters (list_rebuilt): the list
  std::vector<int> cl_fluid;
  std::vector<double> cl_xbuild;    // x, y, z of every atom at LAMMPS' last build (update_clusters)
  int use_clusters();
  int one_viscosity() const;
  void update_clusters();
  double cluster_spacing() const;
  template <int DIM> void pack_sum_records();
  template <int DIM> void pack_force_records();
  void cluster_sums(SPHSimd::Args &args, int density);
  template <int DIM> int cluster_forces(SPHSimd::Args &args, int bodies);

  void allocate();
  void grow(int);
  int simd_logged;
  std::string prune_logged;
  template <int DIM> void gather(int);
  template <int DIM> void gather_continuity(int, int records);
  template <int DIM, class R> void pad_record(int);
  void simd_args(SPHSimd::Args &);
  template <int DIM> void scatter(int);
  template <class K, int NEWTON, int DIM, int CONT> void eval(int);
  template <class K, int NEWTON, int DIM> void eval_continuity();
  template <class K, int NEWTON, int DIM> void eval_contact(int, int, int, int on_clusters);
  template <class K> void eval_density();
  void finish_density();
};

}    // namespace LAMMPS_NS

#endif
#endif
