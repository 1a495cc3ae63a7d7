/* -*- c++ -*- ----------------------------------------------------------
   SPH_SLIP package for LAMMPS: the physics of the vectorised pair kernels
   of pair sph/tvf, written once for a vector wrapper V (sph_simd.h).

   No include guard: pair_sph_tvf_simd.cpp includes this file once per
   target, inside a namespace of its own, with
     V            the wrapper (V::W lanes, V::D doubles, V::M mask, V::sqrt)
     SPH_SIMD_FN  the function attributes of the target
   defined. Every function here carries SPH_SIMD_FN, so that all of it is
   compiled for that target only, whatever the build's flags.

   Each function mirrors a scalar loop of pair_sph_tvf.cpp expression by
   expression (same operations, same order per pair): keep the two in step.
   With ORD (simd/sum ordered) the sums over the neighbours of atom i are
   added in the list order too, and the results are the scalar kernel's bit
   for bit; without it (lanes, the default) each lane sums its share and the
   lanes are added at the end: the same terms in another order.
------------------------------------------------------------------------- */

typedef V::D D;
typedef V::M M;
static constexpr int W = V::W;

#define SPH_SIMD_INLINE static inline SPH_SIMD_FN __attribute__((always_inline))

// dW/dq of the kernels, as SPHKernel::<kernel>::deriv
SPH_SIMD_INLINE D deriv(SPHKernel::Quintic, D q)
{
  const D z = D{};
  // max(2 - q, 0) is (q < 2 ? 2 - q : 0) bit for bit (NaN too: 0), in one
  // instruction instead of a compare and a blend
  const D a = 3.0 - q, a2 = a * a;
  const D b = V::max(2.0 - q, z), b2 = b * b;
  const D c = V::max(1.0 - q, z), c2 = c * c;
  return -5.0 * a2 * a2 + 30.0 * b2 * b2 - 75.0 * c2 * c2;
}
SPH_SIMD_INLINE D deriv(SPHKernel::WendlandC2, D q)
{
  const D a = 1.0 - 0.5 * q;
  return -5.0 * q * a * a * a;
}
SPH_SIMD_INLINE D deriv(SPHKernel::WendlandC4, D q)
{
  const D a = 1.0 - 0.5 * q, a2 = a * a;
  return -(14.0 / 3.0) * q * (1.0 + 2.5 * q) * a2 * a2 * a;
}

// w(q) of the kernels, as SPHKernel::<kernel>::eval
SPH_SIMD_INLINE D value(SPHKernel::Quintic, D q)
{
  const D z = D{};
  const D a = 3.0 - q, a2 = a * a, a4 = a2 * a2;
  const D b = V::max(2.0 - q, z), b2 = b * b, b4 = b2 * b2;
  const D c = V::max(1.0 - q, z), c2 = c * c, c4 = c2 * c2;
  return a4 * a - 6.0 * b4 * b + 15.0 * c4 * c;
}
SPH_SIMD_INLINE D value(SPHKernel::WendlandC2, D q)
{
  const D a = 1.0 - 0.5 * q, a3 = a * a * a;
  return a3 * a * (2.0 * q + 1.0);
}
SPH_SIMD_INLINE D value(SPHKernel::WendlandC4, D q)
{
  const D a = 1.0 - 0.5 * q, a2 = a * a, a5 = a2 * a2 * a;
  return a5 * a * ((35.0 / 12.0) * q * q + 3.0 * q + 1.0);
}

// field off of the W records p[0..W-1]
SPH_SIMD_INLINE D load(const double *const *p, int off)
{
  D v;
  for (int l = 0; l < W; l++) v[l] = p[l][off];
  return v;
}
// all SIZE fields of the W records p[0..W-1], one vector per field (the
// fields a loop does not use are dead code)
template <int SIZE> SPH_SIMD_INLINE void load_record(const double *const *p, D *f)
{
  int o = 0;
  for (; o + 4 <= SIZE; o += 4) V::load4(p, o, f + o);
  if (SIZE - o >= 2) {
    V::load2(p, o, f + o);
    o += 2;
  }
  if (SIZE - o == 1) f[o] = load(p, o);
}
SPH_SIMD_INLINE D loadu(const double *p)
{
  D v;
  memcpy(&v, p, sizeof(D));
  return v;
}
SPH_SIMD_INLINE void storeu(double *p, D v) { memcpy(p, &v, sizeof(D)); }
SPH_SIMD_INLINE D vabs(D x) { return (x < 0.0) ? -x : x; }
SPH_SIMD_INLINE D lanes()
{
  D v;
  for (int l = 0; l < W; l++) v[l] = l;
  return v;
}

// the next W neighbours of a list from jj on: indices (the padding record
// past the end) and record pointers
SPH_SIMD_INLINE void neighbours(const int *jlist, int jj, int rem, int dummy, const double *adata,
                                int size, int *jl, const double **pj)
{
  for (int l = 0; l < W; l++) {
    jl[l] = l < rem ? (jlist[jj + l] & NEIGHMASK) : dummy;
    pj[l] = adata + (long) jl[l] * size;
  }
}

// a sum of atom i: ORD adds the lanes l < rem in list order (the scalar
// kernel's order), else per lane (the lanes added by lane_total at the end)
template <int ORD> SPH_SIMD_INLINE void add_i(double &sum, D &lanesum, D t, int rem)
{
  if (ORD)
    for (int l = 0; l < rem; l++) sum += t[l];
  else
    lanesum += t;
}
template <int ORD> SPH_SIMD_INLINE double lane_total(double sum, D lanesum)
{
  if (!ORD)
    for (int l = 0; l < W; l++) sum += lanesum[l];
  return sum;
}
// s[j] += t for the lanes of m that are owned or (NEWTON) ghosts; the others
// add to the padding slot dummy, so that the loop has no branch
template <int NEWTON> SPH_SIMD_INLINE void add_j(double *s, const int *jl, D t, M m, int rem,
                                                 int nlocal, int dummy)
{
  for (int l = 0; l < rem; l++) s[(m[l] && (NEWTON || jl[l] < nlocal)) ? jl[l] : dummy] += t[l];
}

// the chunk of W neighbours of a list from jj on: their indices jl (the
// padding record past the end) and their SIZE record fields f; returns how
// many are listed (rem <= W)
template <int SIZE> SPH_SIMD_INLINE int next_chunk(const int *jlist, int jj, int jnum, int dummy,
                                                   const double *adata, int *jl, D *f)
{
  const int rem = jnum - jj < W ? jnum - jj : W;
  const double *pj[W];
  neighbours(jlist, jj, rem, dummy, adata, SIZE, jl, pj);
  load_record<SIZE>(pj, f);
  return rem;
}
// dW/dr / r of the chunk for the force loop of this step: all W slots into
// the list-entry cache gc (past jnum they belong to the next atom, which
// writes them after this one; gcache has PAD doubles at its end), and the
// pairs with g != 0 packed in list order to cg, cj from nc on (returns nc)
SPH_SIMD_INLINE int keep_pairs(double *gc, double *cg, int *cj, int nc, D g, const int *jl, int rem)
{
  storeu(gc, g);
  return nc + V::pack(cg + nc, cj + nc, g, jl, rem);
}

/* ----------------------------------------------------------------------
   continuity pass (PairSPHTVF::eval_continuity)
------------------------------------------------------------------------- */

template <class K, int NEWTON, int DIM, int ORD>
static SPH_SIMD_FN void continuity_loop(const SPHSimd::Args &a)
{
  using C = PairSPHTVF::CLayout<DIM>;
  const double *adata = a.adata;
  double *rhosum = a.rhosum;
  const double cutsq_g = a.cutsq, hinv = a.hinv, dnorm = a.dnorm, ddiff = a.ddiff;
  const int nlocal = a.nlocal, dummy = a.dummy;
  const D lane = lanes(), z = D{};
  double *gc = a.gcache;
  int *cj = a.cj;
  double *cg = a.cg;

  for (int ii = 0; ii < a.inum; ii++) {
    const int i = a.ilist[ii];
    const double *ai = adata + (long) i * C::SIZE;
    int nc = 0;
    const int fluid_i = ai[C::VOL] > 0.0;
    const double rho_i = ai[C::RHO], vol_i = fabs(ai[C::VOL]);
    double dri = 0.0;
    D Dri = z;    // lane sums (!ORD)
    const int *jlist = a.firstneigh[i];
    const int jnum = a.numneigh[i];
    for (int jj = 0; jj < jnum; jj += W) {
      int jl[W];
      D f[C::SIZE];
      const int rem = next_chunk<C::SIZE>(jlist, jj, jnum, dummy, adata, jl, f);
      const D volj = f[C::VOL];
      const M fluid_j = volj > 0.0;
      M valid = lane < (double) rem;
      if (!fluid_i) valid &= fluid_j;    // boundary-boundary: nothing
      D d[DIM], rsq = z;
      for (int k = 0; k < DIM; k++) {
        d[k] = ai[C::X + k] - f[C::X + k];
        rsq += d[k] * d[k];
      }
      const M inside = valid & (rsq < cutsq_g);
      const D r = V::sqrt(rsq);
      D g = dnorm * deriv(K(), r * hinv) / r;
      g = inside ? g : z;
      nc = keep_pairs(gc + jj, cg, cj, nc, g, jl, rem);
      const D rho_j = f[C::RHO], vol_j = vabs(volj);
      D vce = z;
      for (int k = 0; k < DIM; k++) vce += (ai[C::V + k] - f[C::V + k]) * d[k];
      vce *= g;
      const D dd = ddiff != 0.0 ? ddiff * (rho_i - rho_j) * g : z;
      if (fluid_i) add_i<ORD>(dri, Dri, vol_j * (rho_i * vce + dd), rem);
      add_j<NEWTON>(rhosum, jl, vol_i * (rho_j * vce - dd), inside & fluid_j, rem, nlocal, dummy);
    }
    rhosum[i] += lane_total<ORD>(dri, Dri);
    a.cnum[ii] = nc;
    gc += jnum;
    cj += jnum;
    cg += jnum;
  }
}

/* ----------------------------------------------------------------------
   density summation (PairSPHTVF::eval_density): rhosum_i = m_i w(0) (owned;
   set by the caller) + sum_j m_j w_ij over every listed pair within the
   cutoff, fluid or boundary. It also leaves, as the continuity pass does,
   dW/dr / r of every list entry and the packed pairs with g != 0 without
   the boundary-boundary ones, for the force loop of the same step
------------------------------------------------------------------------- */

template <class K, int NEWTON, int DIM, int ORD>
static SPH_SIMD_FN void density_loop(const SPHSimd::Args &a)
{
  using C = PairSPHTVF::CLayout<DIM>;
  const double *adata = a.adata;
  double *rhosum = a.rhosum;
  const double cutsq_g = a.cutsq, hinv = a.hinv, dnorm = a.dnorm, mass_all = a.mass_all;
  const int nlocal = a.nlocal, dummy = a.dummy;
  const int *type = a.type;
  const double *mass = a.mass;
  const D lane = lanes(), z = D{};
  double *gc = a.gcache;
  int *cj = a.cj;
  double *cg = a.cg;

  for (int ii = 0; ii < a.inum; ii++) {
    const int i = a.ilist[ii];
    const double *ai = adata + (long) i * C::SIZE;
    int nc = 0;
    const int fluid_i = ai[C::VOL] > 0.0;
    const double mi = mass[type[i]];
    double sum = 0.0;
    D Sum = z;    // lane sums (!ORD)
    const int *jlist = a.firstneigh[i];
    const int jnum = a.numneigh[i];
    for (int jj = 0; jj < jnum; jj += W) {
      int jl[W];
      D f[C::SIZE];
      const int rem = next_chunk<C::SIZE>(jlist, jj, jnum, dummy, adata, jl, f);
      const M listed = lane < (double) rem;
      D rsq = z;
      for (int k = 0; k < DIM; k++) {
        const D dk = ai[C::X + k] - f[C::X + k];
        rsq += dk * dk;
      }
      const M within = listed & (rsq < cutsq_g);
      const D r = V::sqrt(rsq), q = r * hinv;
      const D w = within ? value(K(), q) : z;
      // the force loop's pairs, as the continuity pass packs them
      M valid = within;
      if (!fluid_i) valid &= (f[C::VOL] > 0.0);
      D g = dnorm * deriv(K(), q) / r;
      g = valid ? g : z;
      nc = keep_pairs(gc + jj, cg, cj, nc, g, jl, rem);
      D mj;
      if (mass_all >= 0.0) mj = mass_all + z;
      else
        for (int l = 0; l < W; l++) mj[l] = l < rem ? mass[type[jl[l]]] : 0.0;
      add_i<ORD>(sum, Sum, mj * w, rem);
      add_j<NEWTON>(rhosum, jl, mi * w, within, rem, nlocal, dummy);
    }
    rhosum[i] += lane_total<ORD>(sum, Sum);
    a.cnum[ii] = nc;
    gc += jnum;
    cj += jnum;
    cg += jnum;
  }
}

/* ----------------------------------------------------------------------
   force loop of the staged density (PairSPHTVF::eval<K, NEWTON, DIM, 0>),
   without the virial tally (the caller takes the scalar loop then)
------------------------------------------------------------------------- */

template <class K, int NEWTON, int DIM, int GC, int ORD>
static SPH_SIMD_FN void force_loop(const SPHSimd::Args &a)
{
  using L = PairSPHTVF::Layout<DIM>;
  const double *adata = a.adata;
  double *acc = a.acc;
  const int *type = a.type;
  const double cutsq_g = a.cutsq, hinv = a.hinv, dnorm = a.dnorm, pbg = a.pb, eta_all = a.eta_all;
  const int nlocal = a.nlocal, dummy = a.dummy;
  const double *gc = a.cg;
  const D lane = lanes(), z = D{};
  long pair_at = 0;

  for (int ii = 0; ii < a.inum; ii++) {
    const int i = a.ilist[ii];
    const double *ai = adata + (long) i * L::SIZE;
    const double *etai = a.eta[type[i]];
    const int fluid_i = ai[L::VOL] > 0.0;
    const double rho_i = ai[L::RHO], p_i = ai[L::P], vol_i = fabs(ai[L::VOL]);
    const double volsq_i = vol_i * vol_i;
    double fi[DIM], bi[DIM], dri = 0.0;
    for (int k = 0; k < DIM; k++) fi[k] = bi[k] = 0.0;
    D Fi[DIM], Bi[DIM], Ti = z;    // lane sums (!ORD)
    for (int k = 0; k < DIM; k++) Fi[k] = Bi[k] = z;
    // GC: the pairs with g != 0 that the continuity pass left (already
    // without the masks below); else the whole list
    const int *jlist = GC ? a.cj + pair_at : a.firstneigh[i];
    const int jnum = GC ? a.cnum[ii] : a.numneigh[i];

    for (int jj = 0; jj < jnum; jj += W) {
      int jl[W];
      D f[L::SIZE];
      const int rem = next_chunk<L::SIZE>(jlist, jj, jnum, dummy, adata, jl, f);
      const D volj = f[L::VOL];
      const M fluid_j = volj > 0.0;
      M valid = lane < (double) rem;
      D d[DIM];
      for (int k = 0; k < DIM; k++) d[k] = ai[L::X + k] - f[L::X + k];
      D g;
      if (GC) {
        g = loadu(gc + pair_at + jj);    // past rem: the next atom's, masked
      } else {
        if (!fluid_i) valid &= fluid_j;    // boundary-boundary: see eval_contact()
        D rsq = z;
        for (int k = 0; k < DIM; k++) rsq += d[k] * d[k];
        valid &= (rsq < cutsq_g);
        const D r = V::sqrt(rsq);
        g = dnorm * deriv(K(), r * hinv) / r;
      }
      g = valid ? g : z;    // every term below is proportional to g
      const D rho_j = f[L::RHO], vol_j = vabs(volj);
      D dti = z, dtj = z;
      for (int k = 0; k < DIM; k++) {
        dti += ai[L::DVT + k] * d[k];
        dtj += f[L::DVT + k] * d[k];
      }
      const D s = (volsq_i + vol_j * vol_j) * g;
      const D pij = (rho_j * p_i + rho_i * f[L::P]) / (rho_i + rho_j);
      D eta_ij;
      // padding lanes (past rem: the record at index nall) have no type:
      // atom->type[nall] lies past the last atom (or past the array when
      // nall == nmax), and its eta, however masked by s = 0, would turn the
      // product into NaN when it is not finite
      if (eta_all >= 0.0) eta_ij = eta_all + z;    // one viscosity for every type pair
      else
        for (int l = 0; l < W; l++) eta_ij[l] = l < rem ? etai[type[jl[l]]] : 0.0;
      const D sb = -pbg * s;
      D F[DIM], B[DIM];
      for (int k = 0; k < DIM; k++) {
        F[k] = s * (-pij * d[k] + eta_ij * (ai[L::VVISC + k] - f[L::VVISC + k]) +
                    ai[L::RV + k] * dti + f[L::RV + k] * dtj);
        B[k] = sb * d[k];
      }
      // the sums of atom i: ORD in the list order, as the scalar loop adds
      // them (bit-identical; a masked lane adds a zero); else per lane, the
      // lanes added at the end (another order: differs by round-off)
      if (ORD) {
        for (int l = 0; l < rem; l++)
          for (int k = 0; k < DIM; k++) {
            fi[k] += F[k][l];
            bi[k] += B[k][l];
          }
      } else {
        for (int k = 0; k < DIM; k++) {
          Fi[k] += F[k];
          Bi[k] += B[k];
        }
      }
      // 2D: a boundary atom's DRHO slot holds its lever torque; fluid-fluid
      // pairs have none
      D drj = z;
      if (DIM == 2) {
        const D tq = -0.5 * (d[0] * F[1] - d[1] * F[0]);
        if (!fluid_i) {
          if (ORD)
            for (int l = 0; l < rem; l++) dri += tq[l];
          else
            Ti += valid ? tq : z;
        }
        drj = fluid_j ? z : tq;
      }
      // the atoms j: the first 4 accumulators (2D: F, DRHO, FB x; 3D: F,
      // DRHO) by one vector update per row (x - (-y) is x + y exactly; in 3D
      // DRHO becomes x - (+0) = x, as the scalar loop leaves it), the rest
      // element-wise. The rows of the kept lanes must be distinct atoms: a
      // half list (init_style's request) holds each j once per i
      int keep = 0;
      double *accj[W];
      for (int l = 0; l < W; l++) {
        accj[l] = acc + (long) jl[l] * L::ASIZE;    // past rem: the padding accumulator, not written
        if (l >= rem) continue;
        if (valid[l] && (NEWTON || jl[l] < nlocal)) keep |= 1 << l;
      }
      static_assert(L::F == 0 && L::DRHO == DIM && L::FB == DIM + 1, "accumulator layout");
      D u[4];
      if (DIM == 2) {
        u[0] = F[0];
        u[1] = F[1];
        u[2] = -drj;
        u[3] = B[0];
      } else {
        u[0] = F[0];
        u[1] = F[1];
        u[2] = F[DIM - 1];
        u[3] = z;
      }
      V::sub_rows4(accj, u, keep);
      for (int l = 0; l < rem; l++) {
        if (!(keep & (1 << l))) continue;
        for (int k = (DIM == 2 ? 1 : 0); k < DIM; k++) accj[l][L::FB + k] -= B[k][l];
      }
    }
    if (!ORD)
      for (int l = 0; l < W; l++) {
        for (int k = 0; k < DIM; k++) fi[k] += Fi[k][l], bi[k] += Bi[k][l];
        dri += Ti[l];
      }
    double *acci = acc + (long) i * L::ASIZE;
    for (int k = 0; k < DIM; k++) {
      acci[L::F + k] += fi[k];
      acci[L::FB + k] += bi[k];
    }
    acci[L::DRHO] += dri;
    pair_at += a.numneigh[i];
  }
}

/* ----------------------------------------------------------------------
   the cluster layout (2D and 3D; sph_cluster.h). For each owned cluster ci and
   each cluster cj of its list: the W atoms of cj one vector per field, the
   atoms i of ci one at a time (broadcast). The sums of atom i stay per
   lane until ci's list ends; those of cj are one vector per cluster pair,
   added to cj's accumulators when cj is owned (a ghost cluster's atoms get
   their sums on the rank that owns them, which evaluates the same pair).
   Masks: the cutoff, the roles (boundary-boundary: nothing) and, for
   ci == cj, each pair once (lane > i). The same terms as the list kernels
   above, summed in another order.
------------------------------------------------------------------------- */

// The two passes with one sum per atom (continuity, density summation)
// share the loop over the cluster pairs, cluster_sum_loop<P>. The pass P
// loads the fields of cluster j it needs (load) and evaluates one row, atom
// i of cluster i against the W atoms of cluster j (row): it adds to the sum
// of i (per lane) and of the atoms j, and returns dW/dr / r of the row (0
// where no pair) for the force loop, or false when the row has no pair
// within the cutoff. The loop stores the row's nonzero g packed (V::put),
// with their lane mask: a fifth of the W x W slots hold a pair, and the
// whole slots cost more memory traffic than the kernel arithmetic saved.
// The Args fields are read into local (restrict) pointers: the compiler
// would reload them after every store.
template <class P> static SPH_SIMD_CFN void cluster_sum_loop(const SPHSimd::Args &a, P &pass)
{
  constexpr int NF = P::R::NF;
  const int nco = a.nco;
  const int *__restrict cnreal = a.cnreal, *__restrict cfirst = a.cfirst, *__restrict clist = a.clist;
  const double *__restrict crec = a.crec;
  double *__restrict cacc = a.cacc, *__restrict gq = a.cgs;
  unsigned char *__restrict cgm = a.cgm;
  const unsigned char *__restrict crows = a.crows;
  const D z = D{};
  for (int ci = 0; ci < nco; ci++) {
    const double *I = crec + (long) ci * NF * W;
    const int ni = cnreal[ci];    // the rest is padding
    D Si[W];
    for (int l = 0; l < W; l++) Si[l] = z;
    const int pend = cfirst[ci + 1];
    for (int p = cfirst[ci]; p < pend; p++) {
      const int cj = clist[p];
      pass.load(crec + (long) cj * NF * W);
      D Sj = z;
      unsigned char *gm = cgm + (long) p * W;
      const int diag = cj == ci;
      const unsigned rows = crows[p];
      // every slot of ci, so that the loop unrolls and the sums of i stay in
      // registers, but only the rows that can have a pair evaluated; a
      // boundary atom i sums too, into a slot the caller ignores
#pragma GCC unroll 8
      for (int li = 0; li < W; li++) {
        D g;
        if (((rows >> li) & 1u) && pass.row(I, li, diag, Si[li], Sj, g)) {
          const int m = V::put(gq, g);
          gm[li] = (unsigned char) m;
          gq += __builtin_popcount(m);
        } else
          gm[li] = 0;
      }
      if (cj < nco) {
        double *aj = cacc + (long) cj * W;
        storeu(aj, loadu(aj) + pass.end_j(Sj));
      }
    }
    double *ai = cacc + (long) ci * W;
    for (int li = 0; li < ni; li++) {
      double t = 0.0;
      for (int l = 0; l < W; l++) t += Si[li][l];
      ai[li] += pass.end_i(I, li, t);
    }
  }
}

// x_i - x_j (atom li of record I against the W atoms of j) and its square;
// z only in 3D
template <int DIM, int X>
SPH_SIMD_CFN __attribute__((always_inline)) inline D separation(const double *I, int li, D jx, D jy, D jz,
                                                                D &dx, D &dy, D &dz)
{
  dx = I[X * W + li] - jx, dy = I[(X + 1) * W + li] - jy;
  D rsq = dx * dx + dy * dy;
  if (DIM == 3) {
    dz = I[(X + 2) * W + li] - jz;
    rsq += dz * dz;
  } else
    dz = D{};
  return rsq;
}

// continuity (PairSPHTVF::eval_continuity); DIFF: density diffusion (delta).
// Without diffusion the densities are factored out of the sums: atom i
// sums vol_j (v_ij . x_ij) g and takes rho_i once at the end (end_i), the
// atoms j sum vol_i (v_ij . x_ij) g and take rho_j (0 for a boundary atom)
// once per cluster pair (end_j)
// The fields of cluster j are named members, not arrays: the compiler keeps
// them in registers then (as arrays they cost a load per row, 3% of the pass)
template <class K, int DIFF, int DIM> struct ClusterContinuity {
  using R = SPHCluster::CRec<DIM>;
  double cutsq, hinv, dnorm, ddiff;
  D lane, jx, jy, jz, jvx, jvy, jvz, jrho, vol_j, rhof_j;
  M every, fluid_j;
  SPH_SIMD_CFN explicit ClusterContinuity(const SPHSimd::Args &a) :
      cutsq(a.cutsq), hinv(a.hinv), dnorm(a.dnorm), ddiff(a.ddiff), lane(lanes()), jz(D{}), jvz(D{})
  {
    every = lane >= 0.0;
  }
  SPH_SIMD_CFN __attribute__((always_inline)) void load(const double *J)
  {
    jx = loadu(J + R::X * W), jy = loadu(J + (R::X + 1) * W);
    jvx = loadu(J + R::V * W), jvy = loadu(J + (R::V + 1) * W);
    if (DIM == 3) jz = loadu(J + (R::X + 2) * W), jvz = loadu(J + (R::V + 2) * W);
    jrho = loadu(J + R::RHO * W);
    const D jvol = loadu(J + R::VOL * W);
    fluid_j = jvol > 0.0;
    vol_j = vabs(jvol);
    rhof_j = fluid_j ? jrho : D{};
  }
  SPH_SIMD_CFN __attribute__((always_inline)) D end_j(D Sj) const { return DIFF ? Sj : Sj * rhof_j; }
  SPH_SIMD_CFN __attribute__((always_inline)) double end_i(const double *I, int li, double t) const
  {
    return DIFF ? t : t * I[R::RHO * W + li];
  }
  SPH_SIMD_CFN __attribute__((always_inline)) bool row(const double *I, int li, int diag, D &Si, D &Sj,
                                                      D &g) const
  {
    const D z = D{};
    const double vi = I[R::VOL * W + li], rho_i = I[R::RHO * W + li];
    const double vol_i = fabs(vi);
    D dx, dy, dz;
    const D rsq = separation<DIM, R::X>(I, li, jx, jy, jz, dx, dy, dz);
    // boundary-boundary: nothing; ci == cj: each pair once (lane > i)
    const M valid = (rsq < cutsq) & (vi > 0.0 ? every : fluid_j) & (lane > (double) (diag ? li : -1));
    // most rows of a cluster pair have no pair within the cutoff (about a
    // fifth of the W x W pairs are): skip their arithmetic
    if (!V::any(valid)) return false;
    const D r = V::sqrt(rsq);
    g = dnorm * deriv(K(), r * hinv) / r;
    g = valid ? g : z;
    D vd = (I[R::V * W + li] - jvx) * dx + (I[(R::V + 1) * W + li] - jvy) * dy;
    if (DIM == 3) vd += (I[(R::V + 2) * W + li] - jvz) * dz;
    const D vce = vd * g;
    if (DIFF) {
      const D dd = ddiff * (rho_i - jrho) * g;
      Si += vol_j * (rho_i * vce + dd);
      const D tj = vol_i * (jrho * vce - dd);
      Sj += fluid_j ? tj : z;
    } else {
      Si += vol_j * vce;
      Sj += vol_i * vce;
    }
    return true;
  }
};

// density summation (PairSPHTVF::density_summation): the sums of m w_ij
// of every pair within the cutoff (one mass for every type: a.mass_all), and
// dW/dr / r of the pairs the force loop evaluates, as the continuity pass
// leaves them
template <class K, int DIM> struct ClusterDensity {
  using R = SPHCluster::CRec<DIM>;
  double cutsq, hinv, dnorm, m;
  D lane, jx, jy, jz;
  M every, fluid_j;
  SPH_SIMD_CFN explicit ClusterDensity(const SPHSimd::Args &a) :
      cutsq(a.cutsq), hinv(a.hinv), dnorm(a.dnorm), m(a.mass_all), lane(lanes()), jz(D{})
  {
    every = lane >= 0.0;
  }
  SPH_SIMD_CFN __attribute__((always_inline)) void load(const double *J)
  {
    jx = loadu(J + R::X * W), jy = loadu(J + (R::X + 1) * W);
    if (DIM == 3) jz = loadu(J + (R::X + 2) * W);
    fluid_j = loadu(J + R::VOL * W) > 0.0;
  }
  SPH_SIMD_CFN __attribute__((always_inline)) D end_j(D Sj) const { return Sj; }
  SPH_SIMD_CFN __attribute__((always_inline)) double end_i(const double *, int, double t) const { return t; }
  SPH_SIMD_CFN __attribute__((always_inline)) bool row(const double *I, int li, int diag, D &Si, D &Sj,
                                                      D &g) const
  {
    const D z = D{};
    const double vi = I[R::VOL * W + li];
    D dx, dy, dz;
    const D rsq = separation<DIM, R::X>(I, li, jx, jy, jz, dx, dy, dz);
    const M within = (rsq < cutsq) & (lane > (double) (diag ? li : -1));
    if (!V::any(within)) return false;
    const D r = V::sqrt(rsq), q = r * hinv;
    const D w = within ? value(K(), q) : z;
    const M valid = within & (vi > 0.0 ? every : fluid_j);
    g = dnorm * deriv(K(), q) / r;
    g = valid ? g : z;
    Si += m * w;
    Sj += m * w;
    return true;
  }
};

// CG: dW/dr / r from the continuity pass of this step (a.cgs), else
// computed; VIR: the virial of the pairs (a.cvir: xx, yy, zz, xy, xz, yz,
// LAMMPS' order). LAMMPS' fdotr sum of the forces would be wrong here: an
// owned-ghost pair gives its owned atom its force on each side, and none to
// the ghost image. In 2D a boundary atom's lever torque goes to its
// accumulator T; 3D has no lever torque (the rigid body is 2D)
template <class K, int CG, int VIR, int DIM>
static SPH_SIMD_CFN void cluster_force_loop(const SPHSimd::Args &a)
{
  using R = SPHCluster::FRec<DIM>;
  using A = SPHCluster::Acc<DIM>;
  constexpr int NF = R::NF, NA = A::NA;
  const double cutsq = a.cutsq, hinv = a.hinv, dnorm = a.dnorm, pbg = a.pb, eta = a.eta_all;
  const int nco = a.nco;
  const int *__restrict cnreal = a.cnreal, *__restrict cfirst = a.cfirst, *__restrict clist = a.clist;
  const double *__restrict crec = a.crec, *__restrict gq = a.cgs;
  const unsigned char *__restrict cgm = a.cgm, *__restrict crows = a.crows;
  double *__restrict cacc = a.cacc;
  const D lane = lanes(), z = D{};
  const M every = lane >= 0.0;
  D Vd[DIM], Vxy = z, Vxz = z, Vyz = z;    // virial: diagonal, off-diagonal
  for (int k = 0; k < DIM; k++) Vd[k] = z;
  for (int ci = 0; ci < nco; ci++) {
    const double *I = crec + (long) ci * NF * W;
    const int ni = cnreal[ci];
    // per lane: force, the sum of s x_ij (background force -pb s x_ij); the
    // lever torque of a boundary atom i (rare rows) goes to its slot at once,
    // which keeps W vectors fewer in the registers
    D Fi[DIM][W], Si[DIM][W];
    for (int k = 0; k < DIM; k++)
      for (int l = 0; l < W; l++) Fi[k][l] = Si[k][l] = z;
    double *ai = cacc + (long) ci * NA * W;
    const int pend = cfirst[ci + 1];
    for (int p = cfirst[ci]; p < pend; p++) {
      const int cj = clist[p];
      const double *J = crec + (long) cj * NF * W;
      D jx[DIM], jvv[DIM], jrv[DIM], jdt[DIM];
      for (int k = 0; k < DIM; k++) {
        jx[k] = loadu(J + (R::X + k) * W);
        jvv[k] = loadu(J + (R::VV + k) * W);
        jrv[k] = loadu(J + (R::RV + k) * W);
        jdt[k] = loadu(J + (R::DT + k) * W);
      }
      const D jrho = loadu(J + R::RHO * W), jp = loadu(J + R::P * W), jvol = loadu(J + R::VOL * W);
      const M fluid_j = jvol > 0.0;
      const int bound_j = DIM == 2 && V::any(~fluid_j);    // a boundary atom (or padding) in cluster j
      const D vol_j = vabs(jvol), volsq_j = vol_j * vol_j;
      D G[DIM], H[DIM], Tj = z;
      for (int k = 0; k < DIM; k++) G[k] = H[k] = z;
      D Pd[DIM], Pxy = z, Pxz = z, Pyz = z;
      for (int k = 0; k < DIM; k++) Pd[k] = z;
      const unsigned char *gm = cgm + (long) p * W;
      const int diag = cj == ci;
      // every slot of ci, as in the continuity pass (padding: all masked)
#pragma GCC unroll 8
      for (int li = 0; li < W; li++) {
        const double vi = I[R::VOL * W + li], rho_i = I[R::RHO * W + li], p_i = I[R::P * W + li];
        const int fluid_i = vi > 0.0;
        const double vol_i = fabs(vi), volsq_i = vol_i * vol_i;
        D d[DIM];
        D g;
        if (CG) {
          const int m = gm[li];
          if (!m) continue;    // no pair of this row within the cutoff
          for (int k = 0; k < DIM; k++) d[k] = I[(R::X + k) * W + li] - jx[k];
          g = V::get(gq, m);
          gq += __builtin_popcount(m);
        } else {
          if (!((crows[p] >> li) & 1u)) continue;
          for (int k = 0; k < DIM; k++) d[k] = I[(R::X + k) * W + li] - jx[k];
          D rsq = d[0] * d[0] + d[1] * d[1];
          if (DIM == 3) rsq += d[DIM - 1] * d[DIM - 1];
          const M valid = (rsq < cutsq) & (fluid_i ? every : fluid_j) & (lane > (double) (diag ? li : -1));
          if (!V::any(valid)) continue;
          const D r = V::sqrt(rsq);
          g = dnorm * deriv(K(), r * hinv) / r;
          g = valid ? g : z;
        }
        D dti = I[R::DT * W + li] * d[0], dtj = jdt[0] * d[0];
        for (int k = 1; k < DIM; k++) {
          dti += I[(R::DT + k) * W + li] * d[k];
          dtj += jdt[k] * d[k];
        }
        const D s = (volsq_i + volsq_j) * g;
        const D pij = (jrho * p_i + rho_i * jp) / (rho_i + jrho);
        // the lanes without a pair (g = 0) are zeroed, not just multiplied
        // by zero: between two boundary atoms, which the list never pairs,
        // pij can be inf / inf (a body's extrapolated pressure under an
        // absurd force) and 0 * NaN would reach the sums
        const M live = g != 0.0;
        D f[DIM];
        for (int k = 0; k < DIM; k++) {
          const D fk = s * (-pij * d[k] + eta * (I[(R::VV + k) * W + li] - jvv[k]) +
                            I[(R::RV + k) * W + li] * dti + jrv[k] * dtj);
          f[k] = live ? fk : z;
          const D sk = s * d[k];
          Fi[k][li] += f[k];
          Si[k][li] += sk;
          G[k] += f[k];
          H[k] += sk;
        }
        if (VIR) {
          for (int k = 0; k < DIM; k++) Pd[k] += d[k] * f[k];
          Pxy += d[0] * f[1];
          if (DIM == 3) {
            Pxz += d[0] * f[DIM - 1];
            Pyz += d[1] * f[DIM - 1];
          }
        }
        // 2D: the lever torque of boundary atoms (accumulator T), where one
        // of the pair is one
        if (DIM == 2 && (!fluid_i || bound_j)) {
          const D tq = -0.5 * (d[0] * f[1] - d[1] * f[0]);
          if (!fluid_i) {
            double t = 0.0;
            for (int l = 0; l < W; l++) t += tq[l];
            ai[A::T * W + li] += t;
          }
          Tj += fluid_j ? z : tq;
        }
      }
      if (cj < nco) {
        double *aj = cacc + (long) cj * NA * W;
        for (int k = 0; k < DIM; k++) storeu(aj + (A::F + k) * W, loadu(aj + (A::F + k) * W) - G[k]);
        if (bound_j) storeu(aj + A::T * W, loadu(aj + A::T * W) + Tj);
        for (int k = 0; k < DIM; k++) storeu(aj + (A::FB + k) * W, loadu(aj + (A::FB + k) * W) + pbg * H[k]);
      }
      if (VIR) {
        const double wv = cj < nco ? 1.0 : 0.5;
        for (int k = 0; k < DIM; k++) Vd[k] += wv * Pd[k];
        Vxy += wv * Pxy;
        if (DIM == 3) {
          Vxz += wv * Pxz;
          Vyz += wv * Pyz;
        }
      }
    }
    for (int li = 0; li < ni; li++)
      for (int k = 0; k < DIM; k++) {
        double fk = 0.0, sk = 0.0;
        for (int l = 0; l < W; l++) {
          fk += Fi[k][li][l];
          sk += Si[k][li][l];
        }
        ai[(A::F + k) * W + li] += fk;
        ai[(A::FB + k) * W + li] -= pbg * sk;
      }
  }
  if (VIR) {
    const D *vs[6] = {&Vd[0], &Vd[1], DIM == 3 ? &Vd[DIM - 1] : &z, &Vxy, &Vxz, &Vyz};
    for (int k = 0; k < 6; k++) {
      double t = 0.0;
      for (int l = 0; l < W; l++) t += (*vs[k])[l];
      a.cvir[k] = t;
    }
  }
}

template <class K, int DIM> static SPH_SIMD_CFN void cluster_continuity_k(const SPHSimd::Args &a)
{
  if (a.ddiff != 0.0) {
    ClusterContinuity<K, 1, DIM> pass(a);
    cluster_sum_loop(a, pass);
  } else {
    ClusterContinuity<K, 0, DIM> pass(a);
    cluster_sum_loop(a, pass);
  }
}

SPH_SIMD_CFN void cluster_continuity(const SPHSimd::Args &a)
{
  switch (a.kernel) {
    case SPHKernel::QUINTIC:
      a.dim == 2 ? cluster_continuity_k<SPHKernel::Quintic, 2>(a) : cluster_continuity_k<SPHKernel::Quintic, 3>(a);
      break;
    case SPHKernel::WENDLAND_C2:
      a.dim == 2 ? cluster_continuity_k<SPHKernel::WendlandC2, 2>(a)
                 : cluster_continuity_k<SPHKernel::WendlandC2, 3>(a);
      break;
    default:
      a.dim == 2 ? cluster_continuity_k<SPHKernel::WendlandC4, 2>(a)
                 : cluster_continuity_k<SPHKernel::WendlandC4, 3>(a);
  }
}

template <class K, int DIM> static SPH_SIMD_CFN void cluster_density_k(const SPHSimd::Args &a)
{
  ClusterDensity<K, DIM> pass(a);
  cluster_sum_loop(a, pass);
}

SPH_SIMD_CFN void cluster_density(const SPHSimd::Args &a)
{
  switch (a.kernel) {
    case SPHKernel::QUINTIC:
      a.dim == 2 ? cluster_density_k<SPHKernel::Quintic, 2>(a) : cluster_density_k<SPHKernel::Quintic, 3>(a);
      break;
    case SPHKernel::WENDLAND_C2:
      a.dim == 2 ? cluster_density_k<SPHKernel::WendlandC2, 2>(a)
                 : cluster_density_k<SPHKernel::WendlandC2, 3>(a);
      break;
    default:
      a.dim == 2 ? cluster_density_k<SPHKernel::WendlandC4, 2>(a)
                 : cluster_density_k<SPHKernel::WendlandC4, 3>(a);
  }
}

template <class K, int DIM> static SPH_SIMD_CFN void cluster_force_kd(const SPHSimd::Args &a)
{
  if (a.cvir) a.use_cgs ? cluster_force_loop<K, 1, 1, DIM>(a) : cluster_force_loop<K, 0, 1, DIM>(a);
  else a.use_cgs ? cluster_force_loop<K, 1, 0, DIM>(a) : cluster_force_loop<K, 0, 0, DIM>(a);
}

template <class K> static SPH_SIMD_CFN void cluster_force_k(const SPHSimd::Args &a)
{
  a.dim == 2 ? cluster_force_kd<K, 2>(a) : cluster_force_kd<K, 3>(a);
}

SPH_SIMD_CFN void cluster_force(const SPHSimd::Args &a)
{
  switch (a.kernel) {
    case SPHKernel::QUINTIC: cluster_force_k<SPHKernel::Quintic>(a); break;
    case SPHKernel::WENDLAND_C2: cluster_force_k<SPHKernel::WendlandC2>(a); break;
    default: cluster_force_k<SPHKernel::WendlandC4>(a);
  }
}

/* ----------------------------------------------------------------------
   entry points of this target: kernel x dimension x newton (x gcache)
------------------------------------------------------------------------- */

template <class K, int ORD> static SPH_SIMD_FN void continuity_k(const SPHSimd::Args &a)
{
  if (a.dim == 2) a.newton ? continuity_loop<K, 1, 2, ORD>(a) : continuity_loop<K, 0, 2, ORD>(a);
  else a.newton ? continuity_loop<K, 1, 3, ORD>(a) : continuity_loop<K, 0, 3, ORD>(a);
}

/* ----------------------------------------------------------------------
   pruning of LAMMPS' list (PairSPHTVF::prune): the same entries in the same
   order (a distance test and a role test per pair; no arithmetic result
   depends on the variant)
------------------------------------------------------------------------- */

template <int DIM> static SPH_SIMD_FN void prune_loop(const SPHSimd::Args &a)
{
  const double *xb = a.x;
  const int *mask = a.mask;
  const int fbit = a.fbit, cbody = a.cbody, cwall = a.cwall;
  int *out = a.pl_out;
  double scratch[W];
  for (int ii = 0; ii < a.inum; ii++) {
    const int i = a.ilist[ii];
    const double *xi = xb + 3 * (long) i;
    const int mi = mask[i];
    // j's role bits that keep the pair (PairSPHTVF's pair_partners): any if
    // i is fluid, else j fluid, or i's contact partners (body: walls; wall: bodies)
    const int want = (mi & fbit) ? ~0 : fbit | ((mi & cbody) ? cwall : (mi & cwall) ? cbody : 0);
    const int *jlist = a.firstneigh[i];
    const int jnum = a.numneigh[i];
    int n = 0, bits = 0;
    for (int jj = 0; jj < jnum; jj += W) {
      const int rem = jnum - jj < W ? jnum - jj : W;
      int jr[W];
      const double *pj[W];
      D role;
      for (int l = 0; l < W; l++) {
        jr[l] = l < rem ? jlist[jj + l] : 0;
        const int j = jr[l] & NEIGHMASK;
        const int mj = l < rem ? mask[j] : 0;
        pj[l] = l < rem ? xb + 3 * (long) j : xi;
        role[l] = (mj & want) ? 1.0 : 0.0;
        bits |= mj;
      }
      D f[2];
      V::load2(pj, 0, f);
      const D dx = xi[0] - f[0], dy = xi[1] - f[1];
      D rsq = dx * dx + dy * dy;
      if (DIM == 3) {
        const D dz = xi[2] - load(pj, 2);
        rsq += dz * dz;
      }
      const D keep = (rsq < a.cutsq) ? role : D{};
      n += V::pack(scratch, out + n, keep, jr, rem);
    }
    a.pl_first[i] = out;
    a.pl_num[i] = n;
    a.pl_bnear[i] = (bits & a.bbits) != 0;
    out += n;
  }
}

SPH_SIMD_FN void prune(const SPHSimd::Args &a)
{
  if (a.dim == 2) prune_loop<2>(a);
  else prune_loop<3>(a);
}

template <class K, int ORD> static SPH_SIMD_FN void force_k(const SPHSimd::Args &a)
{
#define SPH_SIMD_FORCE(N, D_)                                              \
  (a.use_gcache ? force_loop<K, N, D_, 1, ORD>(a) : force_loop<K, N, D_, 0, ORD>(a))
  if (a.dim == 2) a.newton ? SPH_SIMD_FORCE(1, 2) : SPH_SIMD_FORCE(0, 2);
  else a.newton ? SPH_SIMD_FORCE(1, 3) : SPH_SIMD_FORCE(0, 3);
#undef SPH_SIMD_FORCE
}

template <class K, int ORD> static SPH_SIMD_FN void density_k(const SPHSimd::Args &a)
{
  if (a.dim == 2) a.newton ? density_loop<K, 1, 2, ORD>(a) : density_loop<K, 0, 2, ORD>(a);
  else a.newton ? density_loop<K, 1, 3, ORD>(a) : density_loop<K, 0, 3, ORD>(a);
}

// the entry point NAME of this target: the kernel and simd/sum dispatch
// over NAME##_k<K, ORD>
#define SPH_SIMD_ENTRY(NAME)                                                           \
  template <int ORD> static SPH_SIMD_FN void NAME##_o(const SPHSimd::Args &a)          \
  {                                                                                    \
    switch (a.kernel) {                                                                \
      case SPHKernel::QUINTIC: NAME##_k<SPHKernel::Quintic, ORD>(a); break;            \
      case SPHKernel::WENDLAND_C2: NAME##_k<SPHKernel::WendlandC2, ORD>(a); break;     \
      default: NAME##_k<SPHKernel::WendlandC4, ORD>(a);                                \
    }                                                                                  \
  }                                                                                    \
  SPH_SIMD_FN void NAME(const SPHSimd::Args &a) { a.ordered ? NAME##_o<1>(a) : NAME##_o<0>(a); }

SPH_SIMD_ENTRY(continuity)
SPH_SIMD_ENTRY(force)
SPH_SIMD_ENTRY(density)
#undef SPH_SIMD_ENTRY

#undef SPH_SIMD_INLINE
