/* -*- c++ -*- ----------------------------------------------------------
   SPH_SLIP package for LAMMPS
   Body-wall contact state (METHOD 4.1). Owned by the body's fix (fix
   rigid/ellipse), which sets it up in init() and says each step whether the
   body is near a wall; read by pair sph/tvf, which evaluates the contact
   pairs on its own neighbour list (no second neighbour pass) and counts them
   here.
------------------------------------------------------------------------- */

#ifndef LMP_SPH_CONTACT_H
#define LMP_SPH_CONTACT_H

#include "lmptype.h"

namespace LAMMPS_NS {

struct SPHContact {
  // boundary pairs of one atom of the body group and one of a wall group
  // interact as if both were fluid (pressure and viscous terms)
  int body = 0;     // group bit of the body's atoms (0: contact off)
  int walls = 0;    // group bits of the walls the body can touch
  // gap < cutoff + skin: a contact pair can exist this step (the pass
  // skips bodies far from every wall)
  int near = 1;
  // contact pairs this rank evaluated in the last force call
  bigint pairs = 0;
  bool active() const { return body && walls && near; }
};

}    // namespace LAMMPS_NS

#endif
