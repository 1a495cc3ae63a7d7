/* ----------------------------------------------------------------------
   SPH_SLIP package for LAMMPS: the cluster layout of pair sph/tvf's
   vectorised passes (see sph_cluster.h)
------------------------------------------------------------------------- */

#include "sph_cluster.h"

#include <algorithm>
#include <cmath>

using namespace LAMMPS_NS;
using namespace SPHCluster;

// atoms lo..hi-1 by (row, x bin), a counting sort; then each row cut into
// clusters of w consecutive atoms. Rows (bands in y, and in z in 3D, sorted
// along x) follow the x-fastest order in which LAMMPS sorts its atoms, so
// that the atoms of consecutive clusters lie close in memory
void Clusters::cut_rows(const double *x, int lo, int hi, double x0, double y0, double z0,
                        double binw, int nbin, int *rb)
{
  const int n = hi - lo;
  for (int r = 0; r <= nrow; r++) rb[r] = nc;
  if (n <= 0) return;
  const long nkey = (long) nrow * nbin;
  count.assign(nkey + 1, 0);
  key.resize(n);
  const int nry = nrow / nrz;
  for (int i = lo; i < hi; i++) {
    const int cy = std::min(nry - 1, std::max(0, (int) ((x[3 * (long) i + 1] - y0) / rowh)));
    const int cz = nrz == 1 ? 0 : std::min(nrz - 1, std::max(0, (int) ((x[3 * (long) i + 2] - z0) / rowh)));
    const int c = cy * nrz + cz;
    const int b = std::min(nbin - 1, std::max(0, (int) ((x[3 * (long) i] - x0) / binw)));
    key[i - lo] = c * nbin + b;
    count[key[i - lo] + 1]++;
  }
  for (long k = 0; k < nkey; k++) count[k + 1] += count[k];
  order.resize(n);
  for (int i = lo; i < hi; i++) order[count[key[i - lo]]++] = i;
  // a cluster ends after w atoms, at the end of a row, and at a gap of more
  // than two spacings along it (4 bins): the ghosts of a periodic box form
  // rows with both ends of the box in them
  for (int m = 0; m < n;) {
    const int row = key[order[m] - lo] / nbin;
    int e = m + 1;
    while (e < n && e - m < w && key[order[e] - lo] / nbin == row &&
           key[order[e] - lo] - key[order[e - 1] - lo] <= 4)
      e++;
    for (int l = 0; l < w; l++) atom.push_back(m + l < e ? order[m + l] : -1);
    nreal.push_back(e - m);
    row_of.push_back(row);
    nc++;
    m = e;
  }
  // rb[r]: the first cluster of row r (rows without atoms: empty ranges)
  {
    int c = rb[0];
    for (int r = 0; r <= nrow; r++) {
      while (c < nc && row_of[c] < r) c++;
      rb[r] = c;
    }
  }
}

// the grid of assign(): rows two spacings high (and deep, 3D), bins of
// half a spacing along x. The edges sit half a bin off the lowest atom: on
// a lattice, atoms on an edge would fall on either side by round-off and
// leave rows of one and of three lines
namespace {
struct Grid {
  double bx0, ry0, rz0, rowh, binw;
  double nry, nrz, nbin;    // counts (as doubles: cells() may be asked of any box)
};
Grid grid_of(const double *x, int nall, double spacing, int dim)
{
  double lo[3] = {x[0], x[1], x[2]}, hi[3] = {x[0], x[1], x[2]};
  for (int i = 1; i < nall; i++)
    for (int k = 0; k < 3; k++) {
      lo[k] = std::min(lo[k], x[3 * (long) i + k]);
      hi[k] = std::max(hi[k], x[3 * (long) i + k]);
    }
  Grid g;
  g.rowh = 2.0 * spacing;
  g.binw = 0.5 * spacing;
  g.ry0 = lo[1] - 0.5 * spacing, g.rz0 = lo[2] - 0.5 * spacing, g.bx0 = lo[0] - 0.25 * spacing;
  g.nry = floor((hi[1] - g.ry0) / g.rowh) + 1;
  g.nrz = dim == 3 ? floor((hi[2] - g.rz0) / g.rowh) + 1 : 1;
  g.nbin = floor((hi[0] - g.bx0) / g.binw) + 1;
  return g;
}
}    // namespace

double Clusters::cells(const double *x, int nall, double spacing, int dim)
{
  if (nall <= 0) return 0.0;
  const Grid g = grid_of(x, nall, spacing, dim);
  return g.nry * g.nrz * g.nbin;
}

void Clusters::assign(const double *x, const int *fluid, int nlocal, int nall, int width,
                      double spacing, int dimension)
{
  w = width;
  dim = dimension;
  nc = nco = 0;
  atom.clear();
  nreal.clear();
  row_of.clear();
  first.assign(1, 0);
  list.clear();
  nrow = 0;
  nrz = 1;
  if (nall <= 0) return;
  // (the caller keeps the grid near the atoms' number: PairSPHTVF::list_rebuilt)
  const Grid g = grid_of(x, nall, spacing, dim);
  rowh = g.rowh;
  nrz = (int) g.nrz;
  nrow = (int) g.nry * nrz;
  const int nbin = (int) g.nbin;
  const double binw = g.binw, ry0 = g.ry0, rz0 = g.rz0, bx0 = g.bx0;
  rowbeg.assign(2 * ((size_t) nrow + 1), 0);
  cut_rows(x, 0, nlocal, bx0, ry0, rz0, binw, nbin, &rowbeg[0]);
  nco = nc;
  cut_rows(x, nlocal, nall, bx0, ry0, rz0, binw, nbin, &rowbeg[nrow + 1]);
  has_fluid.assign(nc, 0);
  slot_fluid.assign((size_t) nc * w, 0);
  xs.resize(3 * (size_t) nc * w);
  for (int c = 0; c < nc; c++)
    for (int l = 0; l < nreal[c]; l++) {
      const int i = atom[(size_t) c * w + l];
      if (fluid[i]) has_fluid[c] = slot_fluid[(size_t) c * w + l] = 1;
      for (int k = 0; k < 3; k++) xs[3 * ((size_t) c * w + l) + k] = k < dim ? x[3 * (long) i + k] : 0.0;
    }
}

// the smallest distance squared from point p to box b (xlo, xhi, ylo, yhi[, zlo, zhi])
template <int DIM> static inline double gap2(const double *b, const double *p)
{
  double s = 0.0;
  for (int k = 0; k < DIM; k++) {
    const double g = std::max(0.0, std::max(b[2 * k] - p[k], p[k] - b[2 * k + 1]));
    s += g * g;
  }
  return s;
}

void Clusters::pairs(const double *x, double cut)
{
  if (dim == 3) pairs_dim<3>(x, cut);
  else pairs_dim<2>(x, cut);
}

template <int DIM> void Clusters::pairs_dim(const double *x, double cut)
{
  constexpr int NB = 2 * DIM;    // box: lo, hi per dimension
  // bounding boxes now, the largest x extent, and how far any atom has
  // moved since assign()
  bb.resize(NB * (size_t) nc);
  double maxext = 0.0, drift2 = 0.0;
  for (int c = 0; c < nc; c++) {
    double *b = &bb[NB * (size_t) c];
    for (int k = 0; k < DIM; k++) b[2 * k] = 1e300, b[2 * k + 1] = -1e300;
    for (int l = 0; l < nreal[c]; l++) {
      const int i = atom[(size_t) c * w + l];
      const double *x0 = &xs[3 * ((size_t) c * w + l)];
      double d2 = 0.0;
      for (int k = 0; k < DIM; k++) {
        const double xk = x[3 * (long) i + k];
        b[2 * k] = std::min(b[2 * k], xk);
        b[2 * k + 1] = std::max(b[2 * k + 1], xk);
        d2 += (xk - x0[k]) * (xk - x0[k]);
      }
      drift2 = std::max(drift2, d2);
    }
    maxext = std::max(maxext, b[1] - b[0]);
  }
  // a cluster's atoms were in its row's band at assign() and have moved at
  // most D since, so two atoms within the cutoff are in rows at most
  // K = 1 + (2 D + cut) / rowh apart (in y, and in z)
  const double drift = sqrt(drift2);
  const int K = 1 + (int) ((2.0 * drift + cut) / rowh);
  const int KZ = DIM == 3 ? K : 0;
  // each row's clusters (owned, then ghost) sorted by the low x of their
  // boxes: those that can reach [xlo - cut, xhi + cut] are then one range,
  // found by bisection (a box is at most maxext wide)
  byx.resize(nc);
  for (int c = 0; c < nc; c++) byx[c] = c;
  for (int set = 0; set < 2; set++)
    for (int r = 0; r < nrow; r++) {
      const int *rb = &rowbeg[set * ((size_t) nrow + 1)];
      std::sort(byx.begin() + rb[r], byx.begin() + rb[r + 1],
                [this](int a, int b) { return bb[NB * (size_t) a] < bb[NB * (size_t) b]; });
    }
  const double cutsq = cut * cut;
  const int nry = nrow / nrz;
  first.assign(nco + 1, 0);
  list.clear();
  for (int ci = 0; ci < nco; ci++) {
    first[ci] = (int) list.size();
    const double *bi = &bb[NB * (size_t) ci];
    const double lo = bi[0] - cut - maxext, hi = bi[1] + cut;
    const int ry = row_of[ci] / nrz, rz = row_of[ci] % nrz;
    for (int set = 0; set < 2; set++) {
      const int *rb = &rowbeg[set * ((size_t) nrow + 1)];
      for (int yy = std::max(0, ry - K); yy <= std::min(nry - 1, ry + K); yy++)
        for (int zz = std::max(0, rz - KZ); zz <= std::min(nrz - 1, rz + KZ); zz++) {
          const int rr = yy * nrz + zz;
          auto from = std::lower_bound(byx.begin() + rb[rr], byx.begin() + rb[rr + 1], lo,
                                       [this](int c, double v) { return bb[NB * (size_t) c] < v; });
          for (auto it = from; it != byx.begin() + rb[rr + 1]; ++it) {
            const int cj = *it;
            const double *bj = &bb[NB * (size_t) cj];
            if (bj[0] > hi) break;
            if (cj < nco && cj < ci) continue;    // owned pairs once
            if (!has_fluid[ci] && !has_fluid[cj]) continue;
            double g2 = 0.0;
            for (int k = 0; k < DIM; k++) {
              const double g = std::max(0.0, std::max(bj[2 * k] - bi[2 * k + 1], bi[2 * k] - bj[2 * k + 1]));
              g2 += g * g;
            }
            if (g2 < cutsq) list.push_back(cj);
          }
        }
    }
    std::sort(list.begin() + first[ci], list.end());
  }
  first[nco] = (int) list.size();
  rows.assign(list.size(), 0);
  for (int ci = 0; ci < nco; ci++)
    for (int p = first[ci]; p < first[ci + 1]; p++) {
      const int cj = list[p];
      const double *bj = &bb[NB * (size_t) cj];
      // ci == cj: the last atom has no partner after it
      const int n = cj == ci ? nreal[ci] - 1 : nreal[ci];
      unsigned m = 0;
      for (int l = 0; l < n; l++) {
        const int i = atom[(size_t) ci * w + l];
        if (!slot_fluid[(size_t) ci * w + l] && !has_fluid[cj]) continue;
        if (gap2<DIM>(bj, x + 3 * (long) i) < cutsq) m |= 1u << l;
      }
      rows[p] = (unsigned char) m;
    }
}

double Clusters::memory_usage() const
{
  return (double) (atom.capacity() + nreal.capacity() + first.capacity() + list.capacity() +
                   key.capacity() + order.capacity() + count.capacity()) * sizeof(int) +
      (double) (row_of.capacity() + rowbeg.capacity() + byx.capacity()) * sizeof(int) +
      (double) (rows.capacity() + gmask.capacity() + has_fluid.capacity() + slot_fluid.capacity()) +
      (double) (rec.capacity() + acc.capacity() + g.capacity() + bb.capacity() + xs.capacity()) * sizeof(double);
}
