/* -*- c++ -*- ----------------------------------------------------------
   SPH_SLIP package for LAMMPS: the cluster layout of pair sph/tvf's
   vectorised 2D passes (issue 14; pair_style keyword simd/layout).

   The atoms (owned and ghost, never mixed in one cluster) are cut into
   clusters of W atoms, W the lanes of the kernel variant: rows two
   spacings high, sorted along x within a row, W consecutive atoms a
   cluster (the last of a row padded). A cluster pair list holds, for
   each owned cluster ci, the clusters whose bounding boxes come within the
   list cutoff: owned cj >= ci (each pair of owned atoms once) and every
   ghost cluster (the pair is then also evaluated by the rank, or for the
   periodic image, that owns the other atom; only the owned atom is
   updated, so no reverse communication is needed). A pair of clusters
   without a fluid atom is not listed.

   The kernels (sph_simd_kernel.h) then load the W atoms of a cluster j as
   one vector per field and evaluate W x W pairs per cluster pair with
   masks for the cutoff and the roles: more pairs than the half list's, but
   no gathers of neighbour records and no scattered updates
   (doc/speed.rst, "The cluster layout").
------------------------------------------------------------------------- */

#ifndef LMP_SPH_SLIP_CLUSTER_H
#define LMP_SPH_SLIP_CLUSTER_H

#include <vector>

namespace LAMMPS_NS {
namespace SPHCluster {

  // per-cluster records, structure of arrays: field f of slot l of cluster
  // c at rec[(c * NF + f) * W + l]. Continuity pass: x, y, vx, vy, rho,
  // signed volume; force loop: x, y, viscous velocity, rho v / 2, vt - v,
  // rho, p, signed volume (PairSPHTVF::Layout<2> without VCONT).
  struct CRec {
    static constexpr int X = 0, Y = 1, VX = 2, VY = 3, RHO = 4, VOL = 5, NF = 6;
  };
  struct FRec {
    static constexpr int X = 0, Y = 1, VVX = 2, VVY = 3, RVX = 4, RVY = 5, DTX = 6, DTY = 7,
                         RHO = 8, P = 9, VOL = 10, NF = 11;
  };
  // per-cluster accumulators: force x, y, drho/dt or lever torque, background force x, y
  // (the order of PairSPHTVF::Layout<2>'s accumulators)
  static constexpr int NACC = 5;
  // a padding slot's position: every pair with it lies beyond any cutoff
  static constexpr double FAR = 1.0e20;

  class Clusters {
   public:
    int w = 0;       // atoms per cluster
    int nc = 0;      // clusters
    int nco = 0;     // the first nco hold owned atoms
    std::vector<int> atom;     // nc * w slots: atom index, -1 for padding (after the atoms)
    std::vector<int> nreal;    // atoms per cluster
    std::vector<int> first;    // the pairs of owned cluster ci: list[first[ci] .. first[ci + 1])
    std::vector<int> list;
    // per cluster pair: bit l set if atom l of cluster i can have a pair in
    // cluster j before the next rebuild (within cut of cluster j's box, the
    // roles allow one, and for ci == cj an atom j after it); about 0.4 of the
    // rows are not, and the passes skip them without arithmetic
    std::vector<unsigned char> rows;
    std::vector<double> rec, acc, g;    // records, accumulators, dW/dr / r packed (at most w * w per cluster pair)
    std::vector<unsigned char> gmask;   // the lanes of g per row (w per cluster pair)

    // the clusters of the atoms: x is atom->x[0] (3 per atom), fluid per
    // atom 1 if fluid, spacing the particle spacing (rows are two of them
    // high). Valid while the atoms keep their indices (until LAMMPS
    // rebuilds its lists)
    void assign(const double *x, const int *fluid, int nlocal, int nall, int width, double spacing);
    // the cluster pair list from the boxes of the clusters at positions x:
    // every pair of atoms closer than cut is in a listed cluster pair
    // (cut: the pair cutoff plus the margin the caller's rebuilds keep)
    void pairs(const double *x, double cut);
    long npairs() const { return (long) list.size(); }
    double memory_usage() const;

   private:
    int nrow = 0;
    double rowh = 0.0;
    std::vector<int> key, order, count;
    std::vector<int> row_of;    // per cluster: its row
    std::vector<int> rowbeg;    // first cluster of each row: owned rows (nrow + 1), then ghost rows
    std::vector<int> byx;       // each row's clusters by the low x of their boxes
    std::vector<double> bb;     // per cluster: xlo, xhi, ylo, yhi
    std::vector<double> xs;     // per slot: x, y at assign()
    std::vector<char> has_fluid;
    std::vector<char> slot_fluid;    // per slot: a fluid atom
    void cut_rows(const double *x, int lo, int hi, double x0, double y0, double binw, int nbin, int *rb);
  };

}    // namespace SPHCluster
}    // namespace LAMMPS_NS

#endif
