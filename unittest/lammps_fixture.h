// A real LAMMPS instance for SPH_SLIP's C++ tests (no mocks).
#ifndef SPH_SLIP_LAMMPS_FIXTURE_H
#define SPH_SLIP_LAMMPS_FIXTURE_H

#include "lammps.h"

#include <string>
#include <vector>

namespace SPHSlipTest {

// new instance with screen and log off
LAMMPS_NS::LAMMPS *open_lammps();
void close_lammps(LAMMPS_NS::LAMMPS *&lmp);
// run each command; throws the LAMMPS exception on an error
void commands(LAMMPS_NS::LAMMPS *lmp, const std::vector<std::string> &cmds);
// message of the error raised by the last command, "" if none
std::string error_of(LAMMPS_NS::LAMMPS *lmp, const std::vector<std::string> &setup,
                     const std::string &bad);
// commands for a periodic 2D SPH box of n x n particles at spacing dx,
// density rho0 = 1, pair sph/tvf (quintic, r_c = 3 dx) and fix sph/tvf
std::vector<std::string> periodic_box(int n, double dx, double c, double eta,
                                      const std::string &newton);

}    // namespace SPHSlipTest

#endif
