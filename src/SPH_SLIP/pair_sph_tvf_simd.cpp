/* ----------------------------------------------------------------------
   SPH_SLIP package for LAMMPS: the vectorised pair kernels of pair
   sph/tvf, one instance of sph_simd_kernel.h per target (see sph_simd.h).
   All headers are included first: only the functions of the kernel file
   carry the target attributes, nothing inline of LAMMPS or the library.
------------------------------------------------------------------------- */

#include "pair_sph_tvf.h"

#include "lmptype.h"
#include "sph_kernel.h"
#include "sph_simd.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

#if SPH_SIMD_X86
namespace LAMMPS_NS {
namespace SPHSimdAVX2 {
  typedef SPHSimd::VecAVX2 V;
#define SPH_SIMD_FN SPH_SIMD_AVX2_FN
#include "sph_simd_kernel.h"
#undef SPH_SIMD_FN
}    // namespace SPHSimdAVX2
namespace SPHSimdAVX512 {
  typedef SPHSimd::VecAVX512 V;
#define SPH_SIMD_FN SPH_SIMD_AVX512_FN
#include "sph_simd_kernel.h"
#undef SPH_SIMD_FN
}    // namespace SPHSimdAVX512
}    // namespace LAMMPS_NS
#endif

void SPHSimd::continuity(int v, const Args &a)
{
#if SPH_SIMD_X86
  if (v == AVX512) SPHSimdAVX512::continuity(a);
  else if (v == AVX2) SPHSimdAVX2::continuity(a);
#else
  (void) v;
  (void) a;
#endif
}

void SPHSimd::force(int v, const Args &a)
{
#if SPH_SIMD_X86
  if (v == AVX512) SPHSimdAVX512::force(a);
  else if (v == AVX2) SPHSimdAVX2::force(a);
#else
  (void) v;
  (void) a;
#endif
}

void SPHSimd::density(int v, const Args &a)
{
#if SPH_SIMD_X86
  if (v == AVX512) SPHSimdAVX512::density(a);
  else if (v == AVX2) SPHSimdAVX2::density(a);
#else
  (void) v;
  (void) a;
#endif
}
