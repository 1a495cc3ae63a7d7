/* -*- c++ -*- ----------------------------------------------------------
   SPH_SLIP package for LAMMPS: command create_ellipse_band
   Creates the boundary particles of a 2D ellipse as a body-fitted band:
   layers parallel to the surface at depths (k + 1/2) dx, each with a
   uniform arc-length spacing dx. A band cut out of the fluid lattice is
   rough on the scale of dx; when the body turns or the fluid slips along
   it, the rough surface drags the fluid through the pressure (measured:
   a free-slip cylinder turning in Couette flow feels 28% of the no-slip
   torque with a lattice band, 0.01% with the fitted one).
------------------------------------------------------------------------- */

#ifdef COMMAND_CLASS
// clang-format off
CommandStyle(create_ellipse_band,CreateEllipseBand);
// clang-format on
#else

#ifndef LMP_CREATE_ELLIPSE_BAND_H
#define LMP_CREATE_ELLIPSE_BAND_H

#include "command.h"

namespace LAMMPS_NS {

class CreateEllipseBand : public Command {
 public:
  CreateEllipseBand(class LAMMPS *lmp) : Command(lmp) {}
  void command(int, char **) override;
};

}    // namespace LAMMPS_NS

#endif
#endif
