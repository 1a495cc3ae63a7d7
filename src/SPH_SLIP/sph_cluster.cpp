/* ----------------------------------------------------------------------
   SPH_SLIP package for LAMMPS: the cluster layout of pair sph/tvf's 2D
   vectorised passes (see sph_cluster.h)
------------------------------------------------------------------------- */

#include "sph_cluster.h"

#include <algorithm>
#include <cmath>

using namespace LAMMPS_NS;
using namespace SPHCluster;

// atoms lo..hi-1 by (row, x bin), a counting sort; then each row cut into
// clusters of w consecutive atoms. Rows (bands in y, sorted along x) follow
// the x-fastest order in which LAMMPS sorts its atoms, so that the atoms of
// consecutive clusters lie close in memory
void Clusters::cut_rows(const double *x, int lo, int hi, double x0, double y0, double rowh,
                        double binw, int nrow, int nbin)
{
  const int n = hi - lo;
  if (n <= 0) return;
  const long nkey = (long) nrow * nbin;
  count.assign(nkey + 1, 0);
  key.resize(n);
  for (int i = lo; i < hi; i++) {
    const int c = std::min(nrow - 1, std::max(0, (int) ((x[3 * (long) i + 1] - y0) / rowh)));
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
    nc++;
    m = e;
  }
}

void Clusters::build(const double *x, const int *fluid, int nlocal, int nall, int width,
                     double spacing, double cut)
{
  w = width;
  nc = nco = 0;
  atom.clear();
  nreal.clear();
  first.assign(1, 0);
  list.clear();
  if (nall <= 0) return;
  double x0 = x[0], x1 = x[0], y0 = x[1], y1 = x[1];
  for (int i = 1; i < nall; i++) {
    x0 = std::min(x0, x[3 * (long) i]);
    x1 = std::max(x1, x[3 * (long) i]);
    y0 = std::min(y0, x[3 * (long) i + 1]);
    y1 = std::max(y1, x[3 * (long) i + 1]);
  }
  // rows two spacings high, x bins of half a spacing (about one atom each
  // in a row: the order within a bin hardly matters). The edges sit half a
  // bin off the lowest atom: on a lattice, atoms on an edge would fall on
  // either side by round-off and leave rows of one and of three lines
  const double rowh = 2.0 * spacing, binw = 0.5 * spacing;
  const double ry0 = y0 - 0.5 * spacing, bx0 = x0 - 0.25 * spacing;
  const int nrow = (int) ((y1 - ry0) / rowh) + 1, nbin = (int) ((x1 - bx0) / binw) + 1;
  cut_rows(x, 0, nlocal, bx0, ry0, rowh, binw, nrow, nbin);
  nco = nc;
  cut_rows(x, nlocal, nall, bx0, ry0, rowh, binw, nrow, nbin);

  // bounding boxes, roles, the largest extent
  bb.resize(4 * (size_t) nc);
  has_fluid.assign(nc, 0);
  double maxext = 0.0;
  ext_x = ext_y = 0.0;
  for (int c = 0; c < nc; c++) {
    double *b = &bb[4 * (size_t) c];
    b[0] = b[2] = 1e300;
    b[1] = b[3] = -1e300;
    for (int l = 0; l < nreal[c]; l++) {
      const int i = atom[(size_t) c * w + l];
      b[0] = std::min(b[0], x[3 * (long) i]);
      b[1] = std::max(b[1], x[3 * (long) i]);
      b[2] = std::min(b[2], x[3 * (long) i + 1]);
      b[3] = std::max(b[3], x[3 * (long) i + 1]);
      if (fluid[i]) has_fluid[c] = 1;
    }
    maxext = std::max(maxext, std::max(b[1] - b[0], b[3] - b[2]));
    ext_x += b[1] - b[0];
    ext_y += b[3] - b[2];
  }
  ext_x /= nc;
  ext_y /= nc;

  // the clusters in cells of the cutoff by their centres: two clusters
  // within the cutoff have centres within cut + maxext in x and in y
  const int ncx = (int) ((x1 - x0) / cut) + 1, ncy = (int) ((y1 - y0) / cut) + 1;
  const int reach = (int) std::ceil((cut + maxext) / cut);
  std::vector<int> cell(nc), cstart((size_t) ncx * ncy + 1, 0), corder(nc);
  for (int c = 0; c < nc; c++) {
    const double *b = &bb[4 * (size_t) c];
    const int cx = std::min(ncx - 1, std::max(0, (int) ((0.5 * (b[0] + b[1]) - x0) / cut)));
    const int cy = std::min(ncy - 1, std::max(0, (int) ((0.5 * (b[2] + b[3]) - y0) / cut)));
    cell[c] = cy * ncx + cx;
    cstart[cell[c] + 1]++;
  }
  for (long k = 0; k < (long) ncx * ncy; k++) cstart[k + 1] += cstart[k];
  {
    std::vector<int> fill(cstart.begin(), cstart.end() - 1);
    for (int c = 0; c < nc; c++) corder[fill[cell[c]]++] = c;
  }
  const double cutsq = cut * cut;
  first.assign(nco + 1, 0);
  for (int ci = 0; ci < nco; ci++) {
    first[ci] = (int) list.size();
    const double *bi = &bb[4 * (size_t) ci];
    const int cx = cell[ci] % ncx, cy = cell[ci] / ncx;
    for (int uy = std::max(0, cy - reach); uy <= std::min(ncy - 1, cy + reach); uy++)
      for (int ux = std::max(0, cx - reach); ux <= std::min(ncx - 1, cx + reach); ux++) {
        const int k = uy * ncx + ux;
        for (int m = cstart[k]; m < cstart[k + 1]; m++) {
          const int cj = corder[m];
          if (cj < nco && cj < ci) continue;    // owned pairs once
          if (!has_fluid[ci] && !has_fluid[cj]) continue;
          const double *bj = &bb[4 * (size_t) cj];
          const double gx = std::max(0.0, std::max(bj[0] - bi[1], bi[0] - bj[1]));
          const double gy = std::max(0.0, std::max(bj[2] - bi[3], bi[2] - bj[3]));
          if (gx * gx + gy * gy < cutsq) list.push_back(cj);
        }
      }
    std::sort(list.begin() + first[ci], list.end());
  }
  first[nco] = (int) list.size();
}

double Clusters::memory_usage() const
{
  return (double) (atom.capacity() + nreal.capacity() + first.capacity() + list.capacity() +
                   key.capacity() + order.capacity() + count.capacity()) * sizeof(int) +
      (double) (rec.capacity() + acc.capacity() + g.capacity() + bb.capacity()) * sizeof(double);
}
