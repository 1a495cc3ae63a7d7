#include "lammps_fixture.h"

#include "exceptions.h"
#include "input.h"
#include "lammps.h"

#include "gtest/gtest.h"
#include <cstdio>
#include <mpi.h>

using namespace LAMMPS_NS;

namespace SPHSlipTest {

static std::string num(double x)
{
  char buf[32];
  snprintf(buf, sizeof(buf), "%.17g", x);
  return buf;
}

LAMMPS *open_lammps()
{
  const char *args[] = {"sph_slip_test", "-log", "none", "-echo", "none", "-screen", "none", "-nocite"};
  return new LAMMPS(8, (char **) args, MPI_COMM_WORLD);
}

void close_lammps(LAMMPS *&lmp)
{
  delete lmp;
  lmp = nullptr;
}

void commands(LAMMPS *lmp, const std::vector<std::string> &cmds)
{
  for (const auto &c : cmds) lmp->input->one(c);
}

std::string error_of(LAMMPS *lmp, const std::vector<std::string> &setup, const std::string &bad)
{
  commands(lmp, setup);
  try {
    lmp->input->one(bad);
  } catch (LAMMPSException &e) {
    return e.what();
  }
  return "";
}

std::vector<std::string> periodic_box(int n, double dx, double c, double eta,
                                      const std::string &newton)
{
  const double L = n * dx;
  return {"units lj",
          "dimension 2",
          "atom_style sph",
          "boundary p p p",
          "newton " + newton,
          "comm_modify vel yes",
          "lattice sq " + num(1.0 / (dx * dx)) + " origin 0.5 0.5 0.0",
          "region box block 0 " + num(L) + " 0 " + num(L) + " " +
              num(-0.5 * dx) + " " + num(0.5 * dx) + " units box",
          "create_box 1 box",
          "create_atoms 1 box",
          "mass 1 " + num(dx * dx),
          "set group all sph/rho 1.0",
          "pair_style sph/tvf " + num(3.0 * dx) + " c " + num(c),
          "pair_coeff * * " + num(eta),
          "neighbor " + num(0.3 * dx) + " bin",
          "neigh_modify every 1 delay 0 check yes"};
}

}    // namespace SPHSlipTest

int main(int argc, char **argv)
{
  MPI_Init(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  int rv = RUN_ALL_TESTS();
  MPI_Finalize();
  return rv;
}
