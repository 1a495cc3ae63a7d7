/* -*- c++ -*- ----------------------------------------------------------
   SPH_SLIP package: the linear weakly-compressible equation of state
   p = c^2 (rho - rho0) + chi, shared by the pair style and the boundary fixes
   (the boundary fix inverts it to turn an extrapolated pressure into rho).
------------------------------------------------------------------------- */

#ifndef LMP_SPH_SLIP_EOS_H
#define LMP_SPH_SLIP_EOS_H

namespace LAMMPS_NS {
namespace SPHSlip {

  struct EOS {
    double rho0 = 1.0;    // reference density
    double c = 1.0;       // artificial sound speed
    double chi = 0.0;     // constant pressure offset (chi_eos)
    double pressure(double rho) const { return c * c * (rho - rho0) + chi; }
    double density(double p) const { return rho0 + (p - chi) / (c * c); }
  };

}    // namespace SPHSlip
}    // namespace LAMMPS_NS

#endif
