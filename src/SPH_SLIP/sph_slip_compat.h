/* -*- c++ -*- ----------------------------------------------------------
   SPH_SLIP package: the only place that knows LAMMPS API versions.

   SPH_SLIP_LAMMPS_VERSION (YYYYMMDD) is derived by cmake/build.sh from the
   tree's src/version.h. The 2022 feature releases replaced
   neighbor->request()+flags by neighbor->add_request() (4May2022) and the
   comm->forward_comm_fix()/..._pair() family by overloads of
   comm->forward_comm()/reverse_comm() (24Mar2022).
------------------------------------------------------------------------- */

#ifndef LMP_SPH_SLIP_COMPAT_H
#define LMP_SPH_SLIP_COMPAT_H

#include "comm.h"
#include "neigh_request.h"
#include "neighbor.h"

#ifndef SPH_SLIP_LAMMPS_VERSION
#error "SPH_SLIP_LAMMPS_VERSION is not defined: build with cmake/build.sh (it reads src/version.h)"
#endif

#define SPH_SLIP_NEW_COMM (SPH_SLIP_LAMMPS_VERSION >= 20220324)
#define SPH_SLIP_NEW_NEIGH (SPH_SLIP_LAMMPS_VERSION >= 20220504)

#include <cstring>

namespace LAMMPS_NS {
namespace SPHSlipCompat {

  // yes/no keyword value: 1, 0, or -1 for anything else (utils::logical()
  // does this from the 2022 releases on; the 2021 tree has no such helper)
  inline int yes_no(const char *val)
  {
    if (strcmp(val, "yes") == 0) return 1;
    if (strcmp(val, "no") == 0) return 0;
    return -1;
  }

  // plain overloads: a derived style pointer converts to Fix* or Pair*
  inline void forward_comm(Comm *comm, Fix *fix, int size = 0)
  {
#if SPH_SLIP_NEW_COMM
    comm->forward_comm(fix, size);
#else
    comm->forward_comm_fix(fix, size);
#endif
  }
  inline void reverse_comm(Comm *comm, Fix *fix, int size = 0)
  {
#if SPH_SLIP_NEW_COMM
    comm->reverse_comm(fix, size);
#else
    comm->reverse_comm_fix(fix, size);
#endif
  }
  inline void forward_comm(Comm *comm, Pair *pair)
  {
#if SPH_SLIP_NEW_COMM
    comm->forward_comm(pair);
#else
    comm->forward_comm_pair(pair);
#endif
  }
  inline void reverse_comm(Comm *comm, Pair *pair)
  {
#if SPH_SLIP_NEW_COMM
    comm->reverse_comm(pair);
#else
    comm->reverse_comm_pair(pair);
#endif
  }

  // default (half, newton-setting) list for a pair style
  inline void request_pair_half(Neighbor *neighbor, Pair *pair, int instance)
  {
#if SPH_SLIP_NEW_NEIGH
    (void) instance;
    neighbor->add_request(pair);
#else
    neighbor->request(pair, instance);
#endif
  }

}    // namespace SPHSlipCompat
}    // namespace LAMMPS_NS

#endif
