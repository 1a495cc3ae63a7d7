/* -*- c++ -*- ----------------------------------------------------------
   SPH_SLIP package: parsing of command arguments shared by its styles.
------------------------------------------------------------------------- */

#ifndef LMP_SPH_SLIP_PARSE_H
#define LMP_SPH_SLIP_PARSE_H

#include "error.h"
#include "lammps.h"
#include "utils.h"

#include <cmath>

namespace LAMMPS_NS {
namespace SPHSlipParse {

  // utils::numeric() takes what strtod() returns, so "1e400" becomes inf
  // and passes every "> 0" check; no number of this package may be inf/nan
  inline double finite(const char *file, int line, const char *style, const char *str,
                       LAMMPS *lmp)
  {
    const double x = utils::numeric(file, line, str, false, lmp);
    if (!std::isfinite(x))
      lmp->error->all(file, line, "{}: {} is not a finite number", style, str);
    return x;
  }

}    // namespace SPHSlipParse
}    // namespace LAMMPS_NS

#endif
