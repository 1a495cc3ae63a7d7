/* -*- c++ -*- ----------------------------------------------------------
   SPH_SLIP package for LAMMPS: the vectorised pair kernels of pair sph/tvf
   (issue 14, first piece) and their run-time dispatch.

   The staged-density path of the pair style (the continuity pass and the
   force loop without continuity terms) has a variant that takes the
   neighbours j of one atom i W at a time (W = 4 doubles for AVX2, 8 for
   AVX-512, 2 for the portable variant), with masks instead of the scalar
   loop's 'continue'. The x86 variants are compiled with function-level
   target attributes (the binary runs on any x86-64), the portable one for
   the build's own target; the variant is chosen when the program runs,
   from the CPU (__builtin_cpu_supports) or by the pair style's simd keyword.
   (On a CPU whose baseline has FMA, e.g. AArch64, GCC may contract the
   scalar loops' products into FMAs while the variants keep fp-contract=off:
   there "ordered" is not bit-identical to scalar; not tested.)

   The variants compute the same operations in the same order per pair as
   the scalar kernel (no FMA contraction: optimize("fp-contract=off"); sqrt
   and division are correctly rounded in both) and update the atoms j in the
   same order. The sums over the neighbours of atom i are either added in
   the list order (simd/sum ordered: the scalar kernel's results bit for
   bit) or per lane, the lanes added at the end (simd/sum lanes, the
   default: faster; differs by round-off, see doc/speed.rst).

   The physics is in sph_simd_kernel.h, written once for a vector wrapper
   V (below) and included once per target by pair_sph_tvf_simd.cpp.
------------------------------------------------------------------------- */

#ifndef LMP_SPH_SLIP_SIMD_H
#define LMP_SPH_SLIP_SIMD_H

#include <cstring>

// GCC only: the vector extensions' ?: and the target and optimize
// attributes are GCC's (clang contracts to FMA and ignores optimize()).
// The portable variant (GCC's generic vectors, no target attribute: SSE2 on
// x86-64, NEON on AArch64) is built with any GCC; AVX2 and AVX-512 on
// x86-64. Elsewhere, or with -DSPH_SLIP_NO_SIMD, only the scalar kernel.
#if defined(__GNUC__) && !defined(__clang__) && !defined(__INTEL_COMPILER) && !defined(SPH_SLIP_NO_SIMD)
#define SPH_SIMD_PORTABLE 1
#else
#define SPH_SIMD_PORTABLE 0
#endif
#if SPH_SIMD_PORTABLE && defined(__x86_64__)
#define SPH_SIMD_X86 1
#include <immintrin.h>
#else
#define SPH_SIMD_X86 0
#endif

namespace LAMMPS_NS {
namespace SPHSimd {

  enum Variant { AUTO = -1, SCALAR = 0, AVX2 = 1, AVX512 = 2, PORTABLE = 3 };

  // keyword value -> variant, -2 for an unknown name
  inline int parse(const char *s)
  {
    if (strcmp(s, "auto") == 0) return AUTO;
    if (strcmp(s, "scalar") == 0) return SCALAR;
    if (strcmp(s, "avx2") == 0) return AVX2;
    if (strcmp(s, "avx512") == 0) return AVX512;
    if (strcmp(s, "portable") == 0) return PORTABLE;
    return -2;
  }
  inline const char *name(int v)
  {
    return v == AUTO ? "auto" : v == AVX2 ? "avx2" : v == AVX512 ? "avx512" : v == PORTABLE ? "portable" : "scalar";
  }
  inline int width(int v) { return v == PORTABLE ? 2 : v == AVX2 ? 4 : v == AVX512 ? 8 : 1; }
  // simd/sum: lanes (0) or ordered (1); -1 for an unknown name
  inline int parse_sum(const char *s)
  {
    return strcmp(s, "lanes") == 0 ? 0 : strcmp(s, "ordered") == 0 ? 1 : -1;
  }
  // doubles of padding the kernels may read or write beyond an array's end
  static constexpr int PAD = 8;

  // this build has the variant's kernels
  inline bool compiled(int v)
  {
    return v == SCALAR || (SPH_SIMD_PORTABLE && v == PORTABLE) || (SPH_SIMD_X86 && (v == AVX2 || v == AVX512));
  }

  // compiled, and this CPU (and its OS) runs it
  inline bool supported(int v)
  {
#if SPH_SIMD_X86
    __builtin_cpu_init();
    // (popcnt: the cluster passes' packed dW/dr / r)
    if (v == AVX2)
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("popcnt");
    if (v == AVX512)
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
          __builtin_cpu_supports("popcnt");
#endif
    return v == SCALAR || (SPH_SIMD_PORTABLE && v == PORTABLE);
  }
  // the variant 'auto' picks: the widest the CPU runs (AVX-512: 0.75 of the
  // scalar step on an AMD Zen 5 host, AVX2 0.82; doc/speed.rst)
  inline int best() { return supported(AVX512) ? AVX512 : supported(AVX2) ? AVX2 : SCALAR; }

  // what one pass over the half neighbour list reads and writes. Records and
  // accumulators as in PairSPHTVF (Layout / CLayout); index 'dummy' (= nall)
  // is a padding record (finite values) and accumulator that the lanes past
  // a list's end and the masked lanes point to.
  struct Args {
    int inum;
    const int *ilist, *numneigh;
    int **firstneigh;
    int nlocal, dummy, kernel, dim, newton;
    int ordered;    // the sums of atom i in list order (bit-identical to scalar), else per lane
    const double *adata;
    double *acc;       // force loop: per-atom accumulators (Layout<DIM>::ASIZE)
    double *rhosum;    // continuity: drho/dt sums
    double *gcache;    // dW/dr / r per list entry: written by continuity, read by the force loop
    int use_gcache;    // force loop: the continuity pass of this step left cj, cg, cnum (else compute g)
    // the pairs of each atom with g != 0, in list order, from the list
    // offset of the atom on: neighbour index and g (written by the
    // continuity pass, read by the force loop, which thus skips the listed
    // pairs beyond the cutoff and the boundary-boundary pairs), their number
    // per ilist entry
    int *cj;
    double *cg;
    int *cnum;
    const int *type;
    double **eta;
    double eta_all;    // >= 0: the viscosity of every type pair (no per-pair lookup), else -1
    const double *mass;    // per type (density summation)
    double mass_all;       // >= 0: the mass of every type, else -1
    double cutsq, hinv, dnorm, pb, ddiff;
    // prune (PairSPHTVF::prune): LAMMPS' list in inum..firstneigh, the
    // pairs kept (within cutsq; fluid i or j, or a body atom and a wall atom
    // of the contact groups cbody, cwall) written from pl_out on, each
    // atom's start and count, and
    // whether it has a neighbour of the boundary bits
    const double *x;    // atom->x[0] (3 doubles per atom)
    const int *mask;
    int fbit, cbody, cwall, bbits;
    int *pl_out, *pl_num;
    int *pl_bnear;    // per atom: a listed j has a bit of bbits (before the distance test)
    int **pl_first;
    // the cluster layout (sph_cluster.h): W atoms per cluster, the
    // first nco owned; the pairs of owned cluster ci clist[cfirst[ci] ..
    // cfirst[ci + 1]); records and accumulators (zeroed by the caller) per
    // cluster, structure of arrays; dW/dr / r of the pairs with g != 0,
    // packed row by row in the order of the loops (cgs, lane masks cgm:
    // written by the continuity pass, read by the force loop when use_cgs)
    int nco;
    const int *cnreal, *cfirst, *clist;
    const double *crec;
    double *cacc, *cgs;
    unsigned char *cgm;    // per row (W per cluster pair): the lanes of cgs' packed g
    const unsigned char *crows;    // per cluster pair: the rows that can have a pair (Clusters::rows)
    // the force loop's virial, 6 doubles (xx, yy, zz, xy, xz, yz of x_ij
    // f_ij, LAMMPS' order; zz, xz, yz are 0 in 2D), when not null: an
    // owned-ghost pair is evaluated on both sides, each side counts half
    double *cvir;
    int use_cgs;
  };

  // the staged continuity pass and the force loop (CONT = 0) in variant v
  // (PORTABLE, AVX2 or AVX512, compiled and supported: the caller checks), and the
  // density summation (eval_density), which leaves the force loop the same
  // packed pairs as the continuity pass
  void continuity(int v, const Args &a);
  void force(int v, const Args &a);
  void density(int v, const Args &a);
  void prune(int v, const Args &a);
  // the continuity pass, the density summation (one mass for every type)
  // and the force loop on the cluster layout (2D and 3D, lane sums)
  void cluster_continuity(int v, const Args &a);
  void cluster_density(int v, const Args &a);
  void cluster_force(int v, const Args &a);

#if SPH_SIMD_PORTABLE
  // The portable wrapper: GCC's generic vectors of 2 doubles, compiled for
  // the build's own target (no target attribute), the operations below lane
  // by lane. Same contract as the x86 wrappers (next), except that put and
  // pack write only the slots they fill.
#define SPH_SIMD_PORTABLE_FN __attribute__((optimize("fp-contract=off")))
  // (2 lanes: one SSE2 / NEON register; with 4, GCC splits every operation
  // into halves through the stack, 2.5 times the scalar step: doc/speed.rst)
  struct VecPortable {
    static constexpr int W = 2;
    typedef double D __attribute__((vector_size(16)));
    typedef long long M __attribute__((vector_size(16)));
    static inline SPH_SIMD_PORTABLE_FN __attribute__((always_inline)) D sqrt(D x)
    {
      D r;
      for (int l = 0; l < W; l++) r[l] = __builtin_sqrt(x[l]);
      return r;
    }
    // y where either is NaN, as maxpd
    static inline SPH_SIMD_PORTABLE_FN __attribute__((always_inline)) D max(D x, D y) { return x > y ? x : y; }
    static inline SPH_SIMD_PORTABLE_FN __attribute__((always_inline)) bool any(M m)
    {
      return (m[0] | m[1]) != 0;
    }
    static inline SPH_SIMD_PORTABLE_FN __attribute__((always_inline)) void
    load4(const double *const *p, int off, D *f)
    {
      for (int k = 0; k < 4; k++)
        for (int l = 0; l < W; l++) f[k][l] = p[l][off + k];
    }
    static inline SPH_SIMD_PORTABLE_FN __attribute__((always_inline)) void
    load2(const double *const *p, int off, D *f)
    {
      for (int k = 0; k < 2; k++)
        for (int l = 0; l < W; l++) f[k][l] = p[l][off + k];
    }
    static inline SPH_SIMD_PORTABLE_FN __attribute__((always_inline)) void
    sub_rows4(double *const *p, const D *u, int keep)
    {
      for (int l = 0; l < W; l++)
        if (keep & (1 << l))
          for (int k = 0; k < 4; k++) p[l][k] -= u[k][l];
    }
    static inline SPH_SIMD_PORTABLE_FN __attribute__((always_inline)) int put(double *p, D g)
    {
      int m = 0, n = 0;
      for (int l = 0; l < W; l++)
        if (!(g[l] == 0.0)) p[n++] = g[l], m |= 1 << l;    // NaN kept
      return m;
    }
    static inline SPH_SIMD_PORTABLE_FN __attribute__((always_inline)) D get(const double *p, int m)
    {
      D r = {0.0, 0.0};
      for (int l = 0, k = 0; l < W; l++)
        if (m & (1 << l)) r[l] = p[k++];
      return r;
    }
    static inline SPH_SIMD_PORTABLE_FN __attribute__((always_inline)) int
    pack(double *cg, int *cj, D g, const int *jl, int rem)
    {
      int n = 0;
      for (int l = 0; l < rem; l++)
        if (!(g[l] == 0.0)) cg[n] = g[l], cj[n] = jl[l], n++;
      return n;
    }
  };
#endif

#if SPH_SIMD_X86
  // The thin vector wrappers: the width W, the double vector D, the mask M
  // (lanes all ones or zero, from comparisons), and what GCC's vector
  // extensions lack or do slowly:
  //   sqrt(x)
  //   max(x, y): maxpd (y where either is NaN)
  //   load4(p, off, f), load2(...): fields off..off+3 (off..off+1) of the W
  //     records p[0..W-1] into f[0..3] (f[0..1]), one vector per field
  //   pack(cg, cj, g, jl, rem): the lanes l < rem with g != 0 (NaN kept, as
  //     the scalar loop's 'g == 0.0' test keeps it), packed in lane order
  //     to cg[] and cj[] (whole vectors are stored: W slots from cg and cj
  //     on are written); returns their number
  //   put(p, g): the lanes of g != 0 (NaN kept), packed in lane order from
  //     p on (W slots written); returns their lane mask
  //   get(p, m): the inverse: lane l of the mask m from the next slot of p
  //     on, the other lanes 0
  // Each moves bits only: no rounding differs from the scalar kernel.
#define SPH_SIMD_AVX2_FN __attribute__((target("avx2,fma"), optimize("fp-contract=off")))
#define SPH_SIMD_AVX512_FN __attribute__((target("avx512f,avx512dq"), optimize("fp-contract=off")))
  struct VecAVX2 {
    static constexpr int W = 4;
    typedef double D __attribute__((vector_size(32)));
    typedef long long M __attribute__((vector_size(32)));
    static inline SPH_SIMD_AVX2_FN __attribute__((always_inline)) D sqrt(D x)
    {
      return (D) _mm256_sqrt_pd((__m256d) x);
    }
    static inline SPH_SIMD_AVX2_FN __attribute__((always_inline)) D max(D x, D y)
    {
      return (D) _mm256_max_pd((__m256d) x, (__m256d) y);
    }
    // a lane of the mask is set
    static inline SPH_SIMD_AVX2_FN __attribute__((always_inline)) bool any(M m)
    {
      return _mm256_movemask_pd((__m256d) m) != 0;
    }
    // 4 x 4 transpose of 4 unaligned row loads
    static inline SPH_SIMD_AVX2_FN __attribute__((always_inline)) void
    load4(const double *const *p, int off, D *f)
    {
      const __m256d r0 = _mm256_loadu_pd(p[0] + off), r1 = _mm256_loadu_pd(p[1] + off);
      const __m256d r2 = _mm256_loadu_pd(p[2] + off), r3 = _mm256_loadu_pd(p[3] + off);
      const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
      const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
      f[0] = (D) _mm256_permute2f128_pd(t0, t2, 0x20);
      f[1] = (D) _mm256_permute2f128_pd(t1, t3, 0x20);
      f[2] = (D) _mm256_permute2f128_pd(t0, t2, 0x31);
      f[3] = (D) _mm256_permute2f128_pd(t1, t3, 0x31);
    }
    static inline SPH_SIMD_AVX2_FN __attribute__((always_inline)) void
    load2(const double *const *p, int off, D *f)
    {
      const __m256d a = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p[0] + off)),
                                             _mm_loadu_pd(p[2] + off), 1);
      const __m256d b = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p[1] + off)),
                                             _mm_loadu_pd(p[3] + off), 1);
      f[0] = (D) _mm256_unpacklo_pd(a, b);
      f[1] = (D) _mm256_unpackhi_pd(a, b);
    }
    // rows p[l][0..3] -= (u[0][l], u[1][l], u[2][l], u[3][l]) for the lanes l
    // of keep (a bit per lane): the 4 x 4 transpose of load4 backwards, one
    // vector read-modify-write per row where the scalar loop does four
    // (the rows of the kept lanes are distinct atoms: a half list holds j once)
    static inline SPH_SIMD_AVX2_FN __attribute__((always_inline)) void
    sub_rows4(double *const *p, const D *u, int keep)
    {
      const __m256d t0 = _mm256_unpacklo_pd((__m256d) u[0], (__m256d) u[1]);
      const __m256d t1 = _mm256_unpackhi_pd((__m256d) u[0], (__m256d) u[1]);
      const __m256d t2 = _mm256_unpacklo_pd((__m256d) u[2], (__m256d) u[3]);
      const __m256d t3 = _mm256_unpackhi_pd((__m256d) u[2], (__m256d) u[3]);
      const __m256d r[4] = {_mm256_permute2f128_pd(t0, t2, 0x20), _mm256_permute2f128_pd(t1, t3, 0x20),
                            _mm256_permute2f128_pd(t0, t2, 0x31), _mm256_permute2f128_pd(t1, t3, 0x31)};
      for (int l = 0; l < W; l++)
        if (keep & (1 << l)) _mm256_storeu_pd(p[l], _mm256_sub_pd(_mm256_loadu_pd(p[l]), r[l]));
    }
    // left-pack with a permutation table per 4-bit mask of kept lanes
    // (dperm: the 32-bit halves of the kept doubles, first)
    alignas(32) static constexpr int dperm[16][8] = {
        {0, 0, 0, 0, 0, 0, 0, 0}, {0, 1, 0, 0, 0, 0, 0, 0}, {2, 3, 0, 0, 0, 0, 0, 0},
        {0, 1, 2, 3, 0, 0, 0, 0}, {4, 5, 0, 0, 0, 0, 0, 0}, {0, 1, 4, 5, 0, 0, 0, 0},
        {2, 3, 4, 5, 0, 0, 0, 0}, {0, 1, 2, 3, 4, 5, 0, 0}, {6, 7, 0, 0, 0, 0, 0, 0},
        {0, 1, 6, 7, 0, 0, 0, 0}, {2, 3, 6, 7, 0, 0, 0, 0}, {0, 1, 2, 3, 6, 7, 0, 0},
        {4, 5, 6, 7, 0, 0, 0, 0}, {0, 1, 4, 5, 6, 7, 0, 0}, {2, 3, 4, 5, 6, 7, 0, 0},
        {0, 1, 2, 3, 4, 5, 6, 7}};
    // the inverse (expand): lane l of mask m takes the k-th packed double,
    // k the set bits of m below l; emask zeroes the other lanes
    alignas(32) static constexpr int eperm[16][8] = {
        {0, 0, 0, 0, 0, 0, 0, 0}, {0, 1, 0, 0, 0, 0, 0, 0}, {0, 0, 0, 1, 0, 0, 0, 0},
        {0, 1, 2, 3, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 1, 0, 0}, {0, 1, 0, 0, 2, 3, 0, 0},
        {0, 0, 0, 1, 2, 3, 0, 0}, {0, 1, 2, 3, 4, 5, 0, 0}, {0, 0, 0, 0, 0, 0, 0, 1},
        {0, 1, 0, 0, 0, 0, 2, 3}, {0, 0, 0, 1, 0, 0, 2, 3}, {0, 1, 2, 3, 0, 0, 4, 5},
        {0, 0, 0, 0, 0, 1, 2, 3}, {0, 1, 0, 0, 2, 3, 4, 5}, {0, 0, 0, 1, 2, 3, 4, 5},
        {0, 1, 2, 3, 4, 5, 6, 7}};
    static inline SPH_SIMD_AVX2_FN __attribute__((always_inline)) int put(double *p, D g)
    {
      const __m256d gv = (__m256d) g;
      const int m = _mm256_movemask_pd(_mm256_cmp_pd(gv, _mm256_setzero_pd(), _CMP_NEQ_UQ));
      const __m256 pg =
          _mm256_permutevar8x32_ps(_mm256_castpd_ps(gv), _mm256_load_si256((const __m256i *) dperm[m]));
      _mm256_storeu_pd(p, _mm256_castps_pd(pg));
      return m;
    }
    static inline SPH_SIMD_AVX2_FN __attribute__((always_inline)) D get(const double *p, int m)
    {
      const __m256 v = _mm256_permutevar8x32_ps(_mm256_castpd_ps(_mm256_loadu_pd(p)),
                                                _mm256_load_si256((const __m256i *) eperm[m]));
      const __m256i keep = _mm256_setr_epi64x(-(m & 1), -((m >> 1) & 1), -((m >> 2) & 1), -((m >> 3) & 1));
      return (D) _mm256_and_pd(_mm256_castps_pd(v), _mm256_castsi256_pd(keep));
    }
    static inline SPH_SIMD_AVX2_FN __attribute__((always_inline)) int
    pack(double *cg, int *cj, D g, const int *jl, int rem)
    {
      alignas(32) static const int iperm[16][8] = {
          {0, 0, 0, 0}, {0, 0, 0, 0}, {1, 0, 0, 0}, {0, 1, 0, 0}, {2, 0, 0, 0}, {0, 2, 0, 0},
          {1, 2, 0, 0}, {0, 1, 2, 0}, {3, 0, 0, 0}, {0, 3, 0, 0}, {1, 3, 0, 0}, {0, 1, 3, 0},
          {2, 3, 0, 0}, {0, 2, 3, 0}, {1, 2, 3, 0}, {0, 1, 2, 3}};
      const __m256d gv = (__m256d) g;
      const int m =
          _mm256_movemask_pd(_mm256_cmp_pd(gv, _mm256_setzero_pd(), _CMP_NEQ_UQ)) & ((1 << rem) - 1);
      const __m256 pg =
          _mm256_permutevar8x32_ps(_mm256_castpd_ps(gv), _mm256_load_si256((const __m256i *) dperm[m]));
      _mm256_storeu_pd(cg, _mm256_castps_pd(pg));
      const __m256i jv = _mm256_castsi128_si256(_mm_loadu_si128((const __m128i *) jl));
      const __m256i pj = _mm256_permutevar8x32_epi32(jv, _mm256_load_si256((const __m256i *) iperm[m]));
      _mm_storeu_si128((__m128i *) cj, _mm256_castsi256_si128(pj));
      return __builtin_popcount(m);
    }
  };
  // AVX-512: the same transposes on 8 records (two rows per 512-bit
  // register, then a two-source permutation), packing by compression
  struct VecAVX512 {
    static constexpr int W = 8;
    typedef double D __attribute__((vector_size(64)));
    typedef long long M __attribute__((vector_size(64)));
    static inline SPH_SIMD_AVX512_FN __attribute__((always_inline)) D sqrt(D x)
    {
      // the masked form: _mm512_sqrt_pd trips a false -Wmaybe-uninitialized in GCC 12
      return (D) _mm512_mask_sqrt_pd((__m512d) x, (__mmask8) 0xFF, (__m512d) x);
    }
    static inline SPH_SIMD_AVX512_FN __attribute__((always_inline)) D max(D x, D y)
    {
      return (D) _mm512_max_pd((__m512d) x, (__m512d) y);
    }
    static inline SPH_SIMD_AVX512_FN __attribute__((always_inline)) bool any(M m)
    {
      return _mm512_test_epi64_mask((__m512i) m, (__m512i) m) != 0;
    }
    static inline SPH_SIMD_AVX512_FN __attribute__((always_inline)) __m512d
    rows2(const double *a, const double *b)
    {
      return _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_loadu_pd(a)), _mm256_loadu_pd(b), 1);
    }
    static inline SPH_SIMD_AVX512_FN __attribute__((always_inline)) void
    load4(const double *const *p, int off, D *f)
    {
      // A_k = rows k and k+4; the unpacks interleave within 128-bit lanes
      const __m512d a0 = rows2(p[0] + off, p[4] + off), a1 = rows2(p[1] + off, p[5] + off);
      const __m512d a2 = rows2(p[2] + off, p[6] + off), a3 = rows2(p[3] + off, p[7] + off);
      const __m512d t0 = _mm512_unpacklo_pd(a0, a1), t1 = _mm512_unpackhi_pd(a0, a1);
      const __m512d t2 = _mm512_unpacklo_pd(a2, a3), t3 = _mm512_unpackhi_pd(a2, a3);
      const __m512i lo = _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13);
      const __m512i hi = _mm512_setr_epi64(2, 3, 10, 11, 6, 7, 14, 15);
      f[0] = (D) _mm512_permutex2var_pd(t0, lo, t2);
      f[1] = (D) _mm512_permutex2var_pd(t1, lo, t3);
      f[2] = (D) _mm512_permutex2var_pd(t0, hi, t2);
      f[3] = (D) _mm512_permutex2var_pd(t1, hi, t3);
    }
    static inline SPH_SIMD_AVX512_FN __attribute__((always_inline)) __m512d
    rows4x2(const double *a, const double *b, const double *c, const double *d)
    {
      __m512d v = _mm512_castpd128_pd512(_mm_loadu_pd(a));
      v = _mm512_insertf64x2(v, _mm_loadu_pd(b), 1);
      v = _mm512_insertf64x2(v, _mm_loadu_pd(c), 2);
      return _mm512_insertf64x2(v, _mm_loadu_pd(d), 3);
    }
    static inline SPH_SIMD_AVX512_FN __attribute__((always_inline)) void
    load2(const double *const *p, int off, D *f)
    {
      const __m512d a = rows4x2(p[0] + off, p[2] + off, p[4] + off, p[6] + off);
      const __m512d b = rows4x2(p[1] + off, p[3] + off, p[5] + off, p[7] + off);
      f[0] = (D) _mm512_unpacklo_pd(a, b);
      f[1] = (D) _mm512_unpackhi_pd(a, b);
    }
    // as VecAVX2::sub_rows4, 8 rows
    static inline SPH_SIMD_AVX512_FN __attribute__((always_inline)) void
    sub_rows4(double *const *p, const D *u, int keep)
    {
      const __m512d t0 = _mm512_unpacklo_pd((__m512d) u[0], (__m512d) u[1]);
      const __m512d t1 = _mm512_unpackhi_pd((__m512d) u[0], (__m512d) u[1]);
      const __m512d t2 = _mm512_unpacklo_pd((__m512d) u[2], (__m512d) u[3]);
      const __m512d t3 = _mm512_unpackhi_pd((__m512d) u[2], (__m512d) u[3]);
      // rows (0, 2), (4, 6) from t0, t2 and (1, 3), (5, 7) from t1, t3
      const __m512i lo = _mm512_setr_epi64(0, 1, 8, 9, 2, 3, 10, 11);
      const __m512i hi = _mm512_setr_epi64(4, 5, 12, 13, 6, 7, 14, 15);
      const __m512d q[4] = {_mm512_permutex2var_pd(t0, lo, t2), _mm512_permutex2var_pd(t1, lo, t3),
                            _mm512_permutex2var_pd(t0, hi, t2), _mm512_permutex2var_pd(t1, hi, t3)};
      for (int l = 0; l < W; l++) {
        if (!(keep & (1 << l))) continue;
        // row l: register q[(l & 1) + 2 (l >= 4)], half (l >> 1) & 1
        const __m512d v = q[(l & 1) + ((l >> 2) << 1)];
        const __m256d r = ((l >> 1) & 1) ? _mm512_extractf64x4_pd(v, 1) : _mm512_castpd512_pd256(v);
        _mm256_storeu_pd(p[l], _mm256_sub_pd(_mm256_loadu_pd(p[l]), r));
      }
    }
    static inline SPH_SIMD_AVX512_FN __attribute__((always_inline)) int put(double *p, D g)
    {
      const __mmask8 m = _mm512_cmp_pd_mask((__m512d) g, _mm512_setzero_pd(), _CMP_NEQ_UQ);
      _mm512_storeu_pd(p, _mm512_maskz_compress_pd(m, (__m512d) g));
      return m;
    }
    static inline SPH_SIMD_AVX512_FN __attribute__((always_inline)) D get(const double *p, int m)
    {
      return (D) _mm512_maskz_expand_pd((__mmask8) m, _mm512_loadu_pd(p));
    }
    static inline SPH_SIMD_AVX512_FN __attribute__((always_inline)) int
    pack(double *cg, int *cj, D g, const int *jl, int rem)
    {
      // the lanes l < rem with g != 0 (NaN kept: _CMP_NEQ_UQ), compressed
      const __mmask8 m = _mm512_cmp_pd_mask((__m512d) g, _mm512_setzero_pd(), _CMP_NEQ_UQ) &
          (__mmask8) ((1 << rem) - 1);
      _mm512_storeu_pd(cg, _mm512_maskz_compress_pd(m, (__m512d) g));
      const __m512i jv = _mm512_castsi256_si512(_mm256_loadu_si256((const __m256i *) jl));
      _mm256_storeu_si256((__m256i *) cj, _mm512_castsi512_si256(_mm512_maskz_compress_epi32((__mmask16) m, jv)));
      return __builtin_popcount((unsigned) m);
    }
  };
#endif

}    // namespace SPHSimd
}    // namespace LAMMPS_NS

#endif
