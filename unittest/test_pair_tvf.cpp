// pair sph/tvf + fix sph/tvf on a real LAMMPS instance: equilibrium,
// momentum conservation (newton on/off), error messages.
#include "lammps_fixture.h"

#include "atom.h"
#include "input.h"
#include "lammps.h"
#include "pair_sph_tvf.h"
#include "force.h"

#include "gtest/gtest.h"
#include <cmath>

using namespace LAMMPS_NS;
using namespace SPHSlipTest;

namespace {

constexpr double DX = 0.05, C = 10.0, ETA = 0.1;

double max_abs(double **a, int n, int dim)
{
  double m = 0.0;
  for (int i = 0; i < n; i++)
    for (int k = 0; k < dim; k++) m = std::fmax(m, std::fabs(a[i][k]));
  return m;
}

// a periodic lattice at rest is an equilibrium: with a non-zero pressure
// (chi) every pair force cancels by symmetry, to round-off
TEST(PairSPHTVF, LatticeAtRestStaysAtRest)
{
  LAMMPS *lmp = open_lammps();
  auto cmds = periodic_box(20, DX, C, ETA, "on");
  cmds[12] += " chi 1.0";
  commands(lmp, cmds);
  commands(lmp, {"fix tvf all sph/tvf reset 5", "timestep 1e-4", "run 0 post no"});
  auto *pair = dynamic_cast<PairSPHTVF *>(lmp->force->pair);
  ASSERT_NE(pair, nullptr);
  const int n = lmp->atom->nlocal;
  // one pair's pressure force at the steepest kernel slope sets the scale
  double dmax = 0.0;
  for (int i = 1; i < 100; i++) dmax = std::fmax(dmax, std::fabs(pair->kernel.dWdr(i * 0.03 * DX)));
  const double vol = DX * DX, fscale = 2.0 * vol * vol * dmax * 1.0;
  const double fbscale = fscale * pair->pb;
  EXPECT_LT(max_abs(lmp->atom->f, n, 3), 1e-12 * fscale * 30);
  EXPECT_LT(max_abs(pair->bgforce, n, 3), 1e-12 * fbscale * 30);
  double drmax = 0.0;
  for (int i = 0; i < n; i++) drmax = std::fmax(drmax, std::fabs(lmp->atom->drho[i]));
  EXPECT_EQ(drmax, 0.0);    // v = 0 exactly

  double **x = lmp->atom->x;
  std::vector<double> x0(2 * n);
  for (int i = 0; i < n; i++) x0[2 * i] = x[i][0], x0[2 * i + 1] = x[i][1];
  commands(lmp, {"run 20 post no"});
  x = lmp->atom->x;
  double dxmax = 0.0;
  for (int i = 0; i < n; i++)
    dxmax = std::fmax(dxmax, std::fabs(x[i][0] - x0[2 * i]) + std::fabs(x[i][1] - x0[2 * i + 1]));
  EXPECT_LT(max_abs(lmp->atom->v, n, 3), 1e-12);
  EXPECT_LT(dxmax, 1e-14);
  // the density reset on a perfect lattice gives the kernel's lattice sum
  // (1 + 6e-5 for the quintic at h = dx), the same for every atom
  double lsum = 0.0;
  for (int a = -4; a <= 4; a++)
    for (int b = -4; b <= 4; b++) lsum += DX * DX * pair->kernel.W(DX * std::sqrt(a * a + b * b));
  EXPECT_NEAR(lsum, 1.0, 1e-4);
  for (int i = 0; i < n; i++) EXPECT_NEAR(lmp->atom->rho[i], lsum, 1e-12);
  close_lammps(lmp);
}

// every term of the pair force is antisymmetric: total momentum of a
// perturbed periodic box is conserved to round-off
class Momentum : public ::testing::TestWithParam<const char *> {};

TEST_P(Momentum, ConservedToRoundOff)
{
  LAMMPS *lmp = open_lammps();
  commands(lmp, periodic_box(12, DX, C, 0.01, GetParam()));
  commands(lmp, {"displace_atoms all random 0.1 0.1 0.0 8271 units lattice",
                 "velocity all create 0.0006 4928 dist gaussian mom yes",
                 "velocity all set NULL NULL 0.0",
                 "fix tvf all sph/tvf reset 7 dt/auto 1.0", "fix 2d all enforce2d"});
  auto momentum = [&](double &px, double &py, double &pabs) {
    px = py = pabs = 0.0;
    double **v = lmp->atom->v;
    for (int i = 0; i < lmp->atom->nlocal; i++) {
      px += v[i][0];
      py += v[i][1];
      pabs += std::fabs(v[i][0]) + std::fabs(v[i][1]);
    }
  };
  double px0, py0, pabs0, px, py, pabs;
  momentum(px0, py0, pabs0);
  commands(lmp, {"run 100 post no"});
  momentum(px, py, pabs);
  ASSERT_TRUE(std::isfinite(pabs));
  EXPECT_GT(pabs, 0.05 * pabs0);    // the flow has not been damped away
  // 100 steps x ~100 pair terms per atom of round-off 1e-16 relative
  EXPECT_LT(std::fabs(px - px0), 1e-11 * pabs0);
  EXPECT_LT(std::fabs(py - py0), 1e-11 * pabs0);
  close_lammps(lmp);
}

INSTANTIATE_TEST_SUITE_P(Newton, Momentum, ::testing::Values("on", "off"));

// bad input: a clear ERROR that names the style and the argument
TEST(PairSPHTVF, Errors)
{
  auto box = periodic_box(6, DX, C, ETA, "on");
  std::vector<std::string> base(box.begin(), box.begin() + 12);
  struct Case {
    std::vector<std::string> setup;
    std::string bad, expect;
  };
  std::vector<Case> cases = {
      {base, "pair_style sph/tvf 0.15", "sound speed keyword c is required"},
      {base, "pair_style sph/tvf -1 c 10", "cutoff -1 must be > 0"},
      {base, "pair_style sph/tvf 0.15 c 0", "sound speed c 0 must be > 0"},
      {base, "pair_style sph/tvf 0.15 c 10 kernel cubic", "unknown kernel cubic"},
      {base, "pair_style sph/tvf 0.15 c 10 pb -2", "pb -2 must be >= 0"},
      {base, "pair_style sph/tvf 0.15 c 10 foo 1", "unknown keyword foo"},
      {box, "pair_coeff * * -1", "viscosity eta -1 must be > 0"},
      {box, "fix 1 all sph/tvf reset -1", "reset interval -1"},
      {box, "fix 1 all sph/tvf dt/auto 0", "dt/auto fraction 0 must be > 0"},
      {box, "fix 1 all sph/tvf bogus", "unknown keyword bogus"},
      {box, "fix 1 all sph/tvf check 0 0.03 warn", "check interval 0 must be > 0"},
      {box, "fix 1 all sph/tvf check 100 -1 warn", "check density limit -1 must be > 0"},
      {box, "fix 1 all sph/tvf check 100 0.03 stop", "check action must be warn or error, not stop"},
      {box, "fix 1 all sph/tvf check 100 0.03", "keyword check needs 3 value(s)"},
      {box, "run 1", "requires fix sph/tvf"},
      {box, "fix 1 all sph/tvf\ncomm_modify vel no\nrun 1", "requires ghost velocities"},
  };
  for (const auto &c : cases) {
    LAMMPS *lmp = open_lammps();
    std::string msg;
    try {
      commands(lmp, c.setup);
      // multi-line "bad" inputs: all lines but the last are setup
      std::vector<std::string> lines;
      size_t s = 0, e;
      while ((e = c.bad.find('\n', s)) != std::string::npos) {
        lines.push_back(c.bad.substr(s, e - s));
        s = e + 1;
      }
      msg = error_of(lmp, lines, c.bad.substr(s));
    } catch (std::exception &e) {
      msg = std::string("setup failed: ") + e.what();
    }
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.bad << " -> '" << msg << "'";
    close_lammps(lmp);
  }
  LAMMPS *lmp = open_lammps();
  std::string msg = error_of(lmp, {"units lj", "atom_style atomic", "region b block 0 1 0 1 0 1",
                                   "create_box 1 b"},
                             "fix 1 all sph/tvf");
  EXPECT_NE(msg.find("requires atom_style sph"), std::string::npos) << msg;
  close_lammps(lmp);
}

}    // namespace
