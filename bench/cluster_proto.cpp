// Issue 14, item 1: does a cluster-pair kernel beat the packed half-list
// kernel of pair sph/tvf in 2D? A prototype of the continuity pass only
// (drho/dt with its Newton j updates and the per-pair dW/dr/r store the
// force loop reads), on one jittered 2D lattice, against the package's own
// AVX-512 continuity pass (SPHSimd::continuity, linked from liblammps) on
// the same atoms. Not a solver: no time step, no boundaries, no MPI.
//
//   g++ -O3 -std=c++11 -I src/SPH_SLIP bench/cluster_proto.cpp -L build/lammps-build
//       -llammps -Wl,-rpath,build/lammps-build -o /tmp/cluster_proto
//   /tmp/cluster_proto [repeats]
//
// Prints ns per atom per pass for each kernel, the pairs each evaluates,
// and the largest relative difference of drho/dt between them.

#include "sph_simd.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

using namespace LAMMPS_NS;

namespace {

constexpr int NX = 256, NY = 160;    // lattice sites (multiples of the cluster blocks)
constexpr double RC = 3.0, SKIN = 0.3, JITTER = 0.15;

struct Atoms {
  int n;
  std::vector<double> x, y, vx, vy, rho, vol;
  std::vector<double> rvx, rvy, tx, ty, p;    // force loop: A = rho v (vt - v) rows, vt - v, pressure
};

Atoms make_atoms()
{
  Atoms a;
  a.n = NX * NY;
  std::mt19937_64 gen(12345);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int iy = 0; iy < NY; iy++)
    for (int ix = 0; ix < NX; ix++) {
      a.x.push_back(ix + 0.5 + JITTER * u(gen));
      a.y.push_back(iy + 0.5 + JITTER * u(gen));
      a.vx.push_back(0.1 * u(gen));
      a.vy.push_back(0.1 * u(gen));
      const double r = 1.0 + 0.01 * u(gen);
      a.rho.push_back(r);
      a.vol.push_back(1.0 / r);
      a.rvx.push_back(0.01 * u(gen));
      a.rvy.push_back(0.01 * u(gen));
      a.tx.push_back(0.01 * u(gen));
      a.ty.push_back(0.01 * u(gen));
      a.p.push_back(100.0 * (r - 1.0));
    }
  return a;
}

double now()
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// quintic dW/dq as the package's kernel has it (dnorm = 1, h = 1)
typedef double D8 __attribute__((vector_size(64)));
typedef long long M8 __attribute__((vector_size(64)));
#define PROTO_FN __attribute__((target("avx512f,avx512dq"), optimize("fp-contract=off")))
static inline PROTO_FN __attribute__((always_inline)) D8 deriv8(D8 q)
{
  const D8 z = D8{};
  const D8 a = 3.0 - q, a2 = a * a;
  const D8 b = (q < 2.0) ? 2.0 - q : z, b2 = b * b;
  const D8 c = (q < 1.0) ? 1.0 - q : z, c2 = c * c;
  return -5.0 * a2 * a2 + 30.0 * b2 * b2 - 75.0 * c2 * c2;
}
static inline PROTO_FN __attribute__((always_inline)) D8 sqrt8(D8 x)
{
  return (D8) _mm512_mask_sqrt_pd((__m512d) x, (__mmask8) 0xFF, (__m512d) x);
}

/* ---- the package's layout: LAMMPS-like atom order, half list, records ---- */

struct ListSetup {
  std::vector<int> order;    // atom of each index (bin-sorted, x fastest in a bin row)
  std::vector<int> ilist, numneigh, jall;
  std::vector<int *> firstneigh;
  std::vector<double> adata;    // CLayout<2>: x, y, vx, vy, rho, vol per atom, + dummy record
  std::vector<double> fdata;    // Layout<2>: x, vvisc, vcont, rv, dvt, rho, p, vol (13), + dummy
  long npairs = 0;
};

ListSetup make_list(const Atoms &a)
{
  ListSetup s;
  const int n = a.n;
  // LAMMPS sorts atoms by bins of half the neighbour cutoff, x fastest
  const double bs = 0.5 * (RC + SKIN);
  const int nbx = (int) std::ceil(NX / bs);
  std::vector<std::pair<long, int>> key(n);
  for (int i = 0; i < n; i++) {
    const long bx = (long) (a.x[i] / bs), by = (long) (a.y[i] / bs);
    key[i] = {(by * nbx + bx) * (long) n + i, i};
  }
  std::sort(key.begin(), key.end());
  s.order.resize(n);
  for (int k = 0; k < n; k++) s.order[k] = key[k].second;
  s.adata.assign((size_t) (n + 1) * 6 + SPHSimd::PAD, 0.0);
  for (int k = 0; k < n; k++) {
    const int i = s.order[k];
    double *r = &s.adata[(size_t) k * 6];
    r[0] = a.x[i]; r[1] = a.y[i]; r[2] = a.vx[i]; r[3] = a.vy[i]; r[4] = a.rho[i]; r[5] = a.vol[i];
  }
  double *dmy = &s.adata[(size_t) n * 6];
  dmy[4] = 1.0; dmy[5] = 1.0;
  s.fdata.assign((size_t) (n + 1) * 13 + SPHSimd::PAD, 0.0);
  for (int k = 0; k < n; k++) {
    const int i = s.order[k];
    double *r = &s.fdata[(size_t) k * 13];
    r[0] = a.x[i]; r[1] = a.y[i]; r[2] = a.vx[i]; r[3] = a.vy[i]; r[4] = a.vx[i]; r[5] = a.vy[i];
    r[6] = a.rvx[i]; r[7] = a.rvy[i]; r[8] = a.tx[i]; r[9] = a.ty[i];
    r[10] = a.rho[i]; r[11] = a.p[i]; r[12] = a.vol[i];
  }
  s.fdata[(size_t) n * 13 + 10] = 1.0;
  s.fdata[(size_t) n * 13 + 12] = 1.0;
  // half list: j > i in the sorted order, within the list cutoff, j ascending
  const double lc2 = (RC + SKIN) * (RC + SKIN);
  const int cb = 4, ncx = NX / cb + 1, ncy = NY / cb + 1;    // search cells of 4 > RC + SKIN
  std::vector<std::vector<int>> cell(ncx * ncy);
  for (int k = 0; k < n; k++) cell[(int) (s.adata[k * 6 + 1] / cb) * ncx + (int) (s.adata[k * 6] / cb)].push_back(k);
  std::vector<std::vector<int>> nb(n);
  for (int k = 0; k < n; k++) {
    const double xk = s.adata[k * 6], yk = s.adata[k * 6 + 1];
    const int cx = (int) (xk / cb), cy = (int) (yk / cb);
    for (int oy = -1; oy <= 1; oy++)
      for (int ox = -1; ox <= 1; ox++) {
        const int ux = cx + ox, uy = cy + oy;
        if (ux < 0 || uy < 0 || ux >= ncx || uy >= ncy) continue;
        for (int j : cell[uy * ncx + ux]) {
          if (j <= k) continue;
          const double dx = xk - s.adata[j * 6], dy = yk - s.adata[j * 6 + 1];
          if (dx * dx + dy * dy < lc2) nb[k].push_back(j);
        }
      }
    std::sort(nb[k].begin(), nb[k].end());
    s.npairs += nb[k].size();
  }
  s.jall.reserve(s.npairs);
  for (int k = 0; k < n; k++) {
    s.ilist.push_back(k);
    s.numneigh.push_back((int) nb[k].size());
    for (int j : nb[k]) s.jall.push_back(j);
  }
  long off = 0;
  for (int k = 0; k < n; k++) {
    s.firstneigh.push_back(s.jall.data() + off);
    off += nb[k].size();
  }
  return s;
}

/* ---- the cluster layout: 4 x 2 blocks of lattice sites, SoA per cluster ---- */

constexpr int CW = 8;    // atoms per cluster = AVX-512 lanes
#ifndef PROTO_BX
#define PROTO_BX 4
#endif
constexpr int BX = PROTO_BX, BY = CW / BX;    // lattice sites per cluster in x and y
struct alignas(64) Cluster {
  double x[CW], y[CW], vx[CW], vy[CW], rho[CW], vol[CW];
};

struct alignas(64) FCluster {
  double x[CW], y[CW], vx[CW], vy[CW], rvx[CW], rvy[CW], tx[CW], ty[CW], rho[CW], p[CW], vol[CW];
};

struct ClusterSetup {
  std::vector<Cluster> c;
  std::vector<FCluster> f;
  std::vector<int> atom;    // atom of each cluster slot
  std::vector<int> cfirst, cj;    // cluster-pair list (cj >= ci), CSR
  long evaluated = 0;             // cluster pairs x 64 (the diagonal ones count 64 too)
};

ClusterSetup make_clusters(const Atoms &a)
{
  ClusterSetup s;
  const int ncx = NX / BX, ncy = NY / BY, nc = ncx * ncy;
  s.c.resize(nc);
  s.f.resize(nc);
  s.atom.resize((size_t) nc * CW);
  std::vector<double> lo_x(nc), hi_x(nc), lo_y(nc), hi_y(nc);
  for (int cy = 0; cy < ncy; cy++)
    for (int cx = 0; cx < ncx; cx++) {
      const int ci = cy * ncx + cx;
      Cluster &c = s.c[ci];
      lo_x[ci] = lo_y[ci] = 1e30;
      hi_x[ci] = hi_y[ci] = -1e30;
      for (int l = 0; l < CW; l++) {
        const int i = (cy * BY + l / BX) * NX + cx * BX + l % BX;
        s.atom[(size_t) ci * CW + l] = i;
        c.x[l] = a.x[i]; c.y[l] = a.y[i]; c.vx[l] = a.vx[i]; c.vy[l] = a.vy[i];
        c.rho[l] = a.rho[i]; c.vol[l] = a.vol[i];
        FCluster &f = s.f[ci];
        f.x[l] = a.x[i]; f.y[l] = a.y[i]; f.vx[l] = a.vx[i]; f.vy[l] = a.vy[i];
        f.rvx[l] = a.rvx[i]; f.rvy[l] = a.rvy[i]; f.tx[l] = a.tx[i]; f.ty[l] = a.ty[i];
        f.rho[l] = a.rho[i]; f.p[l] = a.p[i]; f.vol[l] = a.vol[i];
        lo_x[ci] = std::min(lo_x[ci], a.x[i]); hi_x[ci] = std::max(hi_x[ci], a.x[i]);
        lo_y[ci] = std::min(lo_y[ci], a.y[i]); hi_y[ci] = std::max(hi_y[ci], a.y[i]);
      }
    }
  // cluster pairs whose bounding boxes come within the list cutoff
  const double lc2 = (RC + SKIN) * (RC + SKIN);
  for (int ci = 0; ci < nc; ci++) {
    s.cfirst.push_back((int) s.cj.size());
    const int cx = ci % ncx, cy = ci / ncx;
    const int rx = (int) std::ceil((RC + SKIN) / BX) + 1, ry = (int) std::ceil((RC + SKIN) / BY) + 1;
    for (int oy = 0; oy <= ry; oy++)
      for (int ox = -rx; ox <= rx; ox++) {
        const int ux = cx + ox, uy = cy + oy;
        if (ux < 0 || uy < 0 || ux >= ncx || uy >= ncy) continue;
        const int cj = uy * ncx + ux;
        if (cj < ci) continue;
        const double gx = std::max(0.0, std::max(lo_x[cj] - hi_x[ci], lo_x[ci] - hi_x[cj]));
        const double gy = std::max(0.0, std::max(lo_y[cj] - hi_y[ci], lo_y[ci] - hi_y[cj]));
        if (gx * gx + gy * gy < lc2) s.cj.push_back(cj);
      }
    std::sort(s.cj.begin() + s.cfirst.back(), s.cj.end());
  }
  s.cfirst.push_back((int) s.cj.size());
  s.evaluated = (long) s.cj.size() * CW * CW;
  return s;
}

// drho/dt over the cluster pairs: i atoms broadcast, the 8 j atoms of a
// cluster one vector each field (contiguous loads), j updates one vector
// add per cluster pair, i sums per lane until the end of ci's list; g of
// every evaluated pair stored (the force loop would read it)
PROTO_FN void cluster_continuity(const ClusterSetup &s, double *drho, double *gstore, double cutsq)
{
  const int nc = (int) s.c.size();
  D8 lane;
  for (int l = 0; l < CW; l++) lane[l] = l;
  for (int ci = 0; ci < nc; ci++) {
    const Cluster &I = s.c[ci];
    D8 Di[CW];
    for (int l = 0; l < CW; l++) Di[l] = D8{};
    for (int p = s.cfirst[ci]; p < s.cfirst[ci + 1]; p++) {
      const int cj = s.cj[p];
      const Cluster &J = s.c[cj];
      D8 jx, jy, jvx, jvy, jrho, jvol;
      memcpy(&jx, J.x, 64); memcpy(&jy, J.y, 64); memcpy(&jvx, J.vx, 64);
      memcpy(&jvy, J.vy, 64); memcpy(&jrho, J.rho, 64); memcpy(&jvol, J.vol, 64);
      D8 Dj = D8{};
      double *gp = gstore + (long) p * CW * CW;
      const bool diag = cj == ci;
      for (int li = 0; li < CW; li++) {
        const D8 dx = I.x[li] - jx, dy = I.y[li] - jy;
        const D8 rsq = dx * dx + dy * dy;
        M8 m = rsq < cutsq;
        if (diag) m &= lane > (double) li;
        const D8 r = sqrt8(rsq);
        D8 g = deriv8(r) / r;
        g = m ? g : D8{};
        memcpy(gp + li * CW, &g, 64);
        const D8 vce = ((I.vx[li] - jvx) * dx + (I.vy[li] - jvy) * dy) * g;
        Di[li] += jvol * (I.rho[li] * vce);
        Dj += I.vol[li] * (jrho * vce);
      }
      D8 old;
      memcpy(&old, drho + (long) cj * CW, 64);
      old += Dj;
      memcpy(drho + (long) cj * CW, &old, 64);
    }
    for (int li = 0; li < CW; li++) {
      double t = 0.0;
      for (int l = 0; l < CW; l++) t += Di[li][l];
      drho[(long) ci * CW + li] += t;
    }
  }
}

// the force loop over the cluster pairs (pressure, viscous, artificial
// stress and background terms; the 2D lever torque as the package computes
// it, here zero: every atom is fluid). GSTORE: dW/dr / r from the
// continuity pass's store, else computed again. acc: F x, F y, FB x, FB y
// per cluster slot, 4 blocks of 8
template <int GSTORE>
PROTO_FN void cluster_force(const ClusterSetup &s, double *acc, const double *gstore, double cutsq,
                            double eta, double pb)
{
  const int nc = (int) s.f.size();
  D8 lane;
  for (int l = 0; l < CW; l++) lane[l] = l;
  for (int ci = 0; ci < nc; ci++) {
    const FCluster &I = s.f[ci];
    D8 Fx[CW], Fy[CW], Bx[CW], By[CW];
    for (int l = 0; l < CW; l++) Fx[l] = Fy[l] = Bx[l] = By[l] = D8{};
    for (int p = s.cfirst[ci]; p < s.cfirst[ci + 1]; p++) {
      const int cj = s.cj[p];
      const FCluster &J = s.f[cj];
      D8 jx, jy, jvx, jvy, jrvx, jrvy, jtx, jty, jrho, jp, jvol;
      memcpy(&jx, J.x, 64); memcpy(&jy, J.y, 64); memcpy(&jvx, J.vx, 64); memcpy(&jvy, J.vy, 64);
      memcpy(&jrvx, J.rvx, 64); memcpy(&jrvy, J.rvy, 64); memcpy(&jtx, J.tx, 64);
      memcpy(&jty, J.ty, 64); memcpy(&jrho, J.rho, 64); memcpy(&jp, J.p, 64); memcpy(&jvol, J.vol, 64);
      const M8 fluid_j = jvol > 0.0;
      D8 Gx = D8{}, Gy = D8{}, Hx = D8{}, Hy = D8{}, Tj = D8{};
      const double *gp = gstore + (long) p * CW * CW;
      const bool diag = cj == ci;
      for (int li = 0; li < CW; li++) {
        const D8 dx = I.x[li] - jx, dy = I.y[li] - jy;
        D8 g;
        if (GSTORE) {
          memcpy(&g, gp + li * CW, 64);
        } else {
          const D8 rsq = dx * dx + dy * dy;
          M8 m = rsq < cutsq;
          if (diag) m &= lane > (double) li;
          const D8 r = sqrt8(rsq);
          g = deriv8(r) / r;
          g = m ? g : D8{};
        }
        const double rho_i = I.rho[li], vol_i = I.vol[li];
        const D8 dti = I.tx[li] * dx + I.ty[li] * dy, dtj = jtx * dx + jty * dy;
        const D8 sp = (vol_i * vol_i + jvol * jvol) * g;
        const D8 pij = (jrho * I.p[li] + rho_i * jp) / (rho_i + jrho);
        const D8 sb = -pb * sp;
        const D8 fx = sp * (-pij * dx + eta * (I.vx[li] - jvx) + I.rvx[li] * dti + jrvx * dtj);
        const D8 fy = sp * (-pij * dy + eta * (I.vy[li] - jvy) + I.rvy[li] * dti + jrvy * dtj);
        const D8 bx = sb * dx, by = sb * dy;
        Fx[li] += fx; Fy[li] += fy; Bx[li] += bx; By[li] += by;
        const D8 tq = -0.5 * (dx * fy - dy * fx);
        Tj += fluid_j ? D8{} : tq;
        Gx += fx; Gy += fy; Hx += bx; Hy += by;
      }
      double *aj = acc + (long) cj * 5 * CW;
      D8 t;
      memcpy(&t, aj, 64); t -= Gx; memcpy(aj, &t, 64);
      memcpy(&t, aj + CW, 64); t -= Gy; memcpy(aj + CW, &t, 64);
      memcpy(&t, aj + 2 * CW, 64); t -= Hx; memcpy(aj + 2 * CW, &t, 64);
      memcpy(&t, aj + 3 * CW, 64); t -= Hy; memcpy(aj + 3 * CW, &t, 64);
      memcpy(&t, aj + 4 * CW, 64); t += Tj; memcpy(aj + 4 * CW, &t, 64);
    }
    double *ai = acc + (long) ci * 5 * CW;
    for (int li = 0; li < CW; li++) {
      double fx = 0.0, fy = 0.0, bx = 0.0, by = 0.0;
      for (int l = 0; l < CW; l++) fx += Fx[li][l], fy += Fy[li][l], bx += Bx[li][l], by += By[li][l];
      ai[li] += fx; ai[CW + li] += fy; ai[2 * CW + li] += bx; ai[3 * CW + li] += by;
    }
  }
}

}    // namespace

int main(int argc, char **argv)
{
  const int reps = argc > 1 ? atoi(argv[1]) : 30;
  if (!SPHSimd::supported(SPHSimd::AVX512)) {
    fprintf(stderr, "ERROR: this CPU has no AVX-512; the prototype is AVX-512 only\n");
    return 2;
  }
  const Atoms a = make_atoms();
  const int n = a.n;
  ListSetup L = make_list(a);
  ClusterSetup C = make_clusters(a);

  // inside pairs (r < RC), to state each kernel's pair efficiency
  long inside = 0;
  for (int k = 0; k < n; k++)
    for (int jj = 0; jj < L.numneigh[k]; jj++) {
      const int j = L.firstneigh[k][jj];
      const double dx = L.adata[k * 6] - L.adata[j * 6], dy = L.adata[k * 6 + 1] - L.adata[j * 6 + 1];
      if (dx * dx + dy * dy < RC * RC) inside++;
    }

  // the package's pass
  std::vector<double> rhosum(n + 1 + SPHSimd::PAD), gcache(L.npairs + SPHSimd::PAD),
      cg(L.npairs + SPHSimd::PAD);
  std::vector<int> cj(L.npairs + SPHSimd::PAD), cnum(n);
  SPHSimd::Args args;
  memset(&args, 0, sizeof(args));
  args.inum = n;
  args.ilist = L.ilist.data();
  args.numneigh = L.numneigh.data();
  args.firstneigh = L.firstneigh.data();
  args.nlocal = n;
  args.dummy = n;
  args.kernel = 0;    // quintic
  args.dim = 2;
  args.newton = 1;
  args.ordered = 0;
  args.adata = L.adata.data();
  args.rhosum = rhosum.data();
  args.gcache = gcache.data();
  args.cj = cj.data();
  args.cg = cg.data();
  args.cnum = cnum.data();
  args.cutsq = RC * RC;
  args.hinv = 1.0;
  args.dnorm = 1.0;
  args.ddiff = 0.0;

  std::vector<double> drho_c((size_t) C.c.size() * CW + SPHSimd::PAD);
  std::vector<double> gstore((size_t) C.evaluated + SPHSimd::PAD);

  // the package's force loop of the same step (it reads the pairs the
  // continuity pass packed), on the force records
  const double eta = 0.01, pb = 1.0;
  std::vector<double> acc((size_t) (n + 1) * 5 + SPHSimd::PAD), acc_c((size_t) C.c.size() * 5 * CW);
  std::vector<int> type(n + 1 + SPHSimd::PAD, 1);
  double eta_row[2] = {eta, eta};
  double *eta_rows[2] = {eta_row, eta_row};
  SPHSimd::Args fargs = args;
  fargs.adata = L.fdata.data();
  fargs.acc = acc.data();
  fargs.type = type.data();
  fargs.eta = eta_rows;
  fargs.eta_all = eta;
  fargs.pb = pb;
  fargs.use_gcache = 1;

  // the package's cluster pass on the same clusters (CRec = Cluster's layout)
  std::vector<int> nreal(C.c.size(), CW);
  SPHSimd::Args cargs = args;
  cargs.nco = (int) C.c.size();
  cargs.cnreal = nreal.data();
  cargs.cfirst = C.cfirst.data();
  cargs.clist = C.cj.data();
  cargs.crec = (const double *) C.c.data();
  std::vector<double> drho_p((size_t) C.c.size() * CW + SPHSimd::PAD);
  cargs.cacc = drho_p.data();
  cargs.cgs = gstore.data();
  double best_pc = 1e30;

  double best_l = 1e30, best_c = 1e30, best_lf = 1e30, best_cf = 1e30, best_cf0 = 1e30;
  for (int r = 0; r < reps; r++) {    // interleaved, best of reps
    std::fill(rhosum.begin(), rhosum.end(), 0.0);
    double t0 = now();
    SPHSimd::continuity(SPHSimd::AVX512, args);
    best_l = std::min(best_l, now() - t0);
    std::fill(acc.begin(), acc.end(), 0.0);
    t0 = now();
    SPHSimd::force(SPHSimd::AVX512, fargs);
    best_lf = std::min(best_lf, now() - t0);
    std::fill(drho_c.begin(), drho_c.end(), 0.0);
    t0 = now();
    cluster_continuity(C, drho_c.data(), gstore.data(), RC * RC);
    best_c = std::min(best_c, now() - t0);
    std::fill(drho_p.begin(), drho_p.end(), 0.0);
    t0 = now();
    SPHSimd::cluster_continuity(SPHSimd::AVX512, cargs);
    best_pc = std::min(best_pc, now() - t0);
    std::fill(acc_c.begin(), acc_c.end(), 0.0);
    t0 = now();
    cluster_force<0>(C, acc_c.data(), gstore.data(), RC * RC, eta, pb);
    best_cf0 = std::min(best_cf0, now() - t0);
    std::fill(acc_c.begin(), acc_c.end(), 0.0);
    t0 = now();
    cluster_force<1>(C, acc_c.data(), gstore.data(), RC * RC, eta, pb);
    best_cf = std::min(best_cf, now() - t0);
  }

  // the same drho/dt of every atom (up to the order of the sums)
  std::vector<double> by_atom_l(n), by_atom_c(n);
  for (int k = 0; k < n; k++) by_atom_l[L.order[k]] = rhosum[k];
  for (size_t s = 0; s < C.atom.size(); s++) by_atom_c[C.atom[s]] = drho_c[s];
  double scale = 0.0, diff = 0.0;
  for (int i = 0; i < n; i++) {
    scale = std::max(scale, fabs(by_atom_l[i]));
    diff = std::max(diff, fabs(by_atom_l[i] - by_atom_c[i]));
  }
  // forces: F and FB of every atom
  double fscale = 0.0, fdiff = 0.0;
  std::vector<int> slot(n);
  for (size_t q = 0; q < C.atom.size(); q++) slot[C.atom[q]] = (int) q;
  for (int k = 0; k < n; k++) {
    const int i = L.order[k], q = slot[i], cl = q / CW, l = q % CW;
    const double *pa = &acc[(size_t) k * 5], *ca = &acc_c[(size_t) cl * 5 * CW + l];
    const double pk[4] = {pa[0], pa[1], pa[3], pa[4]}, ck[4] = {ca[0], ca[CW], ca[2 * CW], ca[3 * CW]};
    for (int m = 0; m < 4; m++) {
      fscale = std::max(fscale, fabs(pk[m]));
      fdiff = std::max(fdiff, fabs(pk[m] - ck[m]));
    }
  }
  printf("atoms %d, pairs within r_c %ld (%.2f per atom)\n", n, inside, (double) inside / n);
  printf("packed half list: %ld listed (%.2f per atom, %.0f%% within r_c): %.1f ns/atom/pass, %.2f ns per pair within r_c\n",
         L.npairs, (double) L.npairs / n, 100.0 * inside / L.npairs, 1e9 * best_l / n, 1e9 * best_l / inside);
  printf("clusters %dx%d, 8x8 pairs: %ld cluster pairs, %ld evaluated (%.0f%% within r_c): %.1f ns/atom/pass, %.2f ns per pair within r_c\n",
         BX, BY, (long) C.cj.size(), C.evaluated, 100.0 * inside / C.evaluated, 1e9 * best_c / n, 1e9 * best_c / inside);
  printf("continuity: cluster / packed time %.3f; largest |drho difference| / largest |drho| %.2e\n",
         best_c / best_l, diff / scale);
  printf("continuity: the package's cluster pass %.1f ns/atom/pass\n", 1e9 * best_pc / n);
  printf("force loop: packed (cached pairs) %.1f ns/atom/pass; cluster, g recomputed %.1f, g read back %.1f\n",
         1e9 * best_lf / n, 1e9 * best_cf0 / n, 1e9 * best_cf / n);
  printf("force loop: cluster / packed time %.3f (g recomputed), %.3f (g read back); largest |F difference| / largest |F| %.2e\n",
         best_cf0 / best_lf, best_cf / best_lf, fdiff / fscale);
  printf("both passes: cluster / packed time %.3f (best of %d)\n",
         (best_c + std::min(best_cf, best_cf0)) / (best_l + best_lf), reps);
  return diff / scale < 1e-12 && fdiff / fscale < 1e-12 ? 0 : 1;
}
