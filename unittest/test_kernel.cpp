// Kernels of sph_kernel.h: normalisation, zero first moment, derivative.
#include "sph_kernel.h"

#include "gtest/gtest.h"
#include <cmath>

using namespace LAMMPS_NS::SPHKernel;

namespace {

struct Moments {
  double m0, m1;
};

// lattice sums sum W dx^d and |sum (x - x0) W dx^d| / h around an
// off-lattice point x0 (a smooth compact kernel converges fast in dx)
Moments lattice_moments(const Kernel &k, double dx)
{
  const double x0[3] = {0.123 * dx, -0.377 * dx, 0.261 * dx};
  const int n = static_cast<int>(std::ceil(k.cut / dx)) + 2;
  const int nz = k.dim == 3 ? n : 0;
  double m0 = 0.0, m1[3] = {0.0, 0.0, 0.0};
  for (int i = -n; i <= n; i++)
    for (int j = -n; j <= n; j++)
      for (int l = -nz; l <= nz; l++) {
        const double d[3] = {i * dx - x0[0], j * dx - x0[1], k.dim == 3 ? l * dx - x0[2] : 0.0};
        const double w = k.W(std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
        m0 += w;
        for (int c = 0; c < 3; c++) m1[c] += w * d[c];
      }
  const double vol = std::pow(dx, k.dim);
  return {m0 * vol, std::sqrt(m1[0] * m1[0] + m1[1] * m1[1] + m1[2] * m1[2]) * vol / k.h};
}

class KernelTest : public ::testing::TestWithParam<std::tuple<int, int>> {};

TEST_P(KernelTest, NormalisedWithZeroFirstMoment)
{
  const int type = std::get<0>(GetParam()), dim = std::get<1>(GetParam());
  const double h = 0.7;
  Kernel k(type, dim, support(type) * h);
  EXPECT_DOUBLE_EQ(k.h, h);
  // fine lattice: 8 points per h in 2D, 6 in 3D
  Moments m = lattice_moments(k, h / (dim == 2 ? 8.0 : 6.0));
  EXPECT_NEAR(m.m0, 1.0, 1e-6) << name(type) << " " << dim << "D";
  EXPECT_LT(m.m1, 1e-6) << name(type) << " " << dim << "D";
}

TEST_P(KernelTest, DerivativeMatchesFiniteDifference)
{
  const int type = std::get<0>(GetParam()), dim = std::get<1>(GetParam());
  Kernel k(type, dim, support(type) * 0.5);
  const double eps = 1e-6 * k.h;
  double dmax = 0.0;
  for (int i = 1; i < 200; i++) dmax = std::fmax(dmax, std::fabs(k.dWdr(i * k.cut / 200.0)));
  for (int i = 1; i < 200; i++) {
    const double r = i * k.cut / 200.0;
    const double fd = (k.W(r + eps) - k.W(r - eps)) / (2.0 * eps);
    // central difference error ~ eps^2 W''' : far below 1e-6 of the scale
    EXPECT_NEAR(k.dWdr(r), fd, 1e-6 * dmax) << name(type) << " r/h=" << r / k.h;
  }
  EXPECT_EQ(k.W(k.cut), 0.0);
  EXPECT_EQ(k.dWdr(k.cut * 1.01), 0.0);
  EXPECT_LT(k.dWdr(0.5 * k.cut), 0.0);    // monotone decreasing inside
}

INSTANTIATE_TEST_SUITE_P(AllKernels, KernelTest,
                         ::testing::Combine(::testing::Values(QUINTIC, WENDLAND_C2, WENDLAND_C4),
                                            ::testing::Values(2, 3)));

TEST(Kernel, Names)
{
  EXPECT_EQ(parse("quintic"), QUINTIC);
  EXPECT_EQ(parse("wendland/c2"), WENDLAND_C2);
  EXPECT_EQ(parse("wendland/c4"), WENDLAND_C4);
  EXPECT_EQ(parse("cubic"), -1);
}

}    // namespace
