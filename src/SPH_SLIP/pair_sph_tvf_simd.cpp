/* ----------------------------------------------------------------------
   SPH_SLIP package for LAMMPS: the vectorised pair kernels of pair
   sph/tvf, one instance of sph_simd_kernel.h per target (see sph_simd.h).
   All headers are included first: only the functions of the kernel file
   carry the target attributes, nothing inline of LAMMPS or the library.
------------------------------------------------------------------------- */

#include "pair_sph_tvf.h"

#include "lmptype.h"
#include "sph_cluster.h"
#include "sph_kernel.h"
#include "sph_simd.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

#if SPH_SIMD_PORTABLE
namespace LAMMPS_NS {
namespace SPHSimdPortable {
  typedef SPHSimd::VecPortable V;
#define SPH_SIMD_FN SPH_SIMD_PORTABLE_FN
#define SPH_SIMD_CFN __attribute__((optimize("fp-contract=fast")))
#include "sph_simd_kernel.h"
#undef SPH_SIMD_FN
#undef SPH_SIMD_CFN
}    // namespace SPHSimdPortable
}    // namespace LAMMPS_NS
#endif

#if SPH_SIMD_X86
namespace LAMMPS_NS {
namespace SPHSimdAVX2 {
  typedef SPHSimd::VecAVX2 V;
#define SPH_SIMD_FN SPH_SIMD_AVX2_FN
#define SPH_SIMD_CFN __attribute__((target("avx2,fma,popcnt"), optimize("fp-contract=fast")))
#include "sph_simd_kernel.h"
#undef SPH_SIMD_FN
#undef SPH_SIMD_CFN
}    // namespace SPHSimdAVX2
namespace SPHSimdAVX512 {
  typedef SPHSimd::VecAVX512 V;
#define SPH_SIMD_FN SPH_SIMD_AVX512_FN
#define SPH_SIMD_CFN __attribute__((target("avx512f,avx512dq,popcnt"), optimize("fp-contract=fast")))
#include "sph_simd_kernel.h"
#undef SPH_SIMD_FN
#undef SPH_SIMD_CFN
}    // namespace SPHSimdAVX512
}    // namespace LAMMPS_NS
#endif

#if SPH_SIMD_X86
alignas(32) constexpr int SPHSimd::VecAVX2::dperm[16][8];
alignas(32) constexpr int SPHSimd::VecAVX2::eperm[16][8];
#endif

// the run-time choice of the target for each entry point
#if SPH_SIMD_X86
#define SPH_SIMD_DISPATCH(NAME)                                 \
  void SPHSimd::NAME(int v, const Args &a)                      \
  {                                                             \
    if (v == AVX512) SPHSimdAVX512::NAME(a);                    \
    else if (v == AVX2) SPHSimdAVX2::NAME(a);                   \
    else if (v == PORTABLE) SPHSimdPortable::NAME(a);           \
  }
#elif SPH_SIMD_PORTABLE
#define SPH_SIMD_DISPATCH(NAME)                                 \
  void SPHSimd::NAME(int v, const Args &a)                      \
  {                                                             \
    if (v == PORTABLE) SPHSimdPortable::NAME(a);                \
  }
#else
#define SPH_SIMD_DISPATCH(NAME) \
  void SPHSimd::NAME(int, const Args &) {}
#endif

SPH_SIMD_DISPATCH(continuity)
SPH_SIMD_DISPATCH(force)
SPH_SIMD_DISPATCH(density)
SPH_SIMD_DISPATCH(prune)
SPH_SIMD_DISPATCH(cluster_continuity)
SPH_SIMD_DISPATCH(cluster_density)
SPH_SIMD_DISPATCH(cluster_force)
#undef SPH_SIMD_DISPATCH
