/* -*- c++ -*- ----------------------------------------------------------
   SPH_SLIP package for LAMMPS: the cluster layout of pair sph/tvf's
   vectorised passes, 2D and 3D (issue 14; pair_style keyword simd/layout).

   The atoms (owned and ghost, never mixed in one cluster) are cut into
   clusters of W atoms, W the lanes of the kernel variant: rows two
   spacings high (in 3D also two deep: a column of 2 x 2 spacings), sorted
   along x within a row, W consecutive atoms a cluster (the last of a row
   padded). A cluster pair list holds, for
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
  // c at rec[(c * NF + f) * W + l]; a vector field starts at its offset
  // (x at X, y at X + 1, ...). Continuity pass: x, v, rho, signed volume;
  // force loop: x, viscous velocity, rho v / 2, vt - v, rho, p, signed
  // volume (PairSPHTVF::Layout<DIM> without VCONT)
  template <int DIM> struct CRec {
    static constexpr int X = 0, V = DIM, RHO = 2 * DIM, VOL = 2 * DIM + 1, NF = 2 * DIM + 2;
  };
  template <int DIM> struct FRec {
    static constexpr int X = 0, VV = DIM, RV = 2 * DIM, DT = 3 * DIM, RHO = 4 * DIM, P = RHO + 1,
                         VOL = RHO + 2, NF = RHO + 3;
  };
  // per-cluster accumulators, the order of PairSPHTVF::Layout<DIM>'s: force,
  // the lever torque (2D; unused in 3D), background force
  template <int DIM> struct Acc {
    static constexpr int F = 0, T = DIM, FB = DIM + 1, NA = 2 * DIM + 1;
  };
  // the largest record and accumulator set (3D), for the buffers' size
  static constexpr int NF_MAX = FRec<3>::NF, NACC_MAX = Acc<3>::NA;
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
    // high, and in 3D two deep), dim 2 or 3. Valid while the atoms keep
    // their indices (until LAMMPS rebuilds its lists)
    void assign(const double *x, const int *fluid, int nlocal, int nall, int width, double spacing,
                int dim);
    // the cells (rows x bins along x) of the grid assign() sorts the atoms
    // into: it grows with the box of the atoms, not with their number (an
    // atom far from the others makes it huge); about nall / 2 to nall in a
    // box filled with fluid
    static double cells(const double *x, int nall, double spacing, int dim);
    // the cluster pair list from the boxes of the clusters at positions x:
    // every pair of atoms closer than cut is in a listed cluster pair
    // (cut: the pair cutoff plus the margin the caller's rebuilds keep)
    void pairs(const double *x, double cut);
    long npairs() const { return (long) list.size(); }
    double memory_usage() const;

   private:
    int dim = 2;
    int nrow = 0, nrz = 1;    // rows: (y band, z band) = (row / nrz, row % nrz); nrz = 1 in 2D
    double rowh = 0.0;
    std::vector<int> key, order, count;
    std::vector<int> row_of;    // per cluster: its row
    std::vector<int> rowbeg;    // first cluster of each row: owned rows (nrow + 1), then ghost rows
    std::vector<int> byx;       // each row's clusters by the low x of their boxes
    std::vector<double> bb;     // per cluster: xlo, xhi, ylo, yhi (, zlo, zhi in 3D)
    std::vector<double> xs;     // per slot: x, y, z at assign()
    std::vector<char> has_fluid;
    std::vector<char> slot_fluid;    // per slot: a fluid atom
    template <int DIM> void pairs_dim(const double *x, double cut);
    void cut_rows(const double *x, int lo, int hi, double x0, double y0, double z0, double binw, int nbin,
                  int *rb);
  };

}    // namespace SPHCluster
}    // namespace LAMMPS_NS

#endif
