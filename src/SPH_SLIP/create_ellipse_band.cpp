/* ----------------------------------------------------------------------
   SPH_SLIP package for LAMMPS: command create_ellipse_band
   See doc/create_ellipse_band.rst.
------------------------------------------------------------------------- */

#include "create_ellipse_band.h"

#include "atom.h"
#include "atom_vec.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "sph_ellipse.h"
#include "sph_slip_parse.h"

#include <algorithm>
#include <cmath>
#include <vector>

using namespace LAMMPS_NS;

/* ----------------------------------------------------------------------
   create_ellipse_band type a b xc yc theta_deg dx depth
------------------------------------------------------------------------- */

void CreateEllipseBand::command(int narg, char **arg)
{
  if (domain->box_exist == 0) error->all(FLERR, "create_ellipse_band command before create_box");
  if (domain->dimension != 2) error->all(FLERR, "create_ellipse_band requires a 2d simulation");
  if (domain->triclinic) error->all(FLERR, "create_ellipse_band requires an orthogonal box");
  if (narg != 8)
    error->all(FLERR, "Illegal create_ellipse_band command: expected type a b xc yc theta dx depth, got {} "
               "arguments", narg);
  const int type = utils::inumeric(FLERR, arg[0], false, lmp);
  const double a = SPHSlipParse::finite(FLERR, "create_ellipse_band", arg[1], lmp);
  const double b = SPHSlipParse::finite(FLERR, "create_ellipse_band", arg[2], lmp);
  const double xc = SPHSlipParse::finite(FLERR, "create_ellipse_band", arg[3], lmp);
  const double yc = SPHSlipParse::finite(FLERR, "create_ellipse_band", arg[4], lmp);
  const double th = SPHSlipParse::finite(FLERR, "create_ellipse_band", arg[5], lmp) * M_PI / 180.0;
  const double dx = SPHSlipParse::finite(FLERR, "create_ellipse_band", arg[6], lmp);
  const double depth = SPHSlipParse::finite(FLERR, "create_ellipse_band", arg[7], lmp);
  if (type < 1 || type > atom->ntypes)
    error->all(FLERR, "create_ellipse_band: atom type {} is not between 1 and {}", arg[0], atom->ntypes);
  auto finite_positive = [&](double v, const char *name, const char *s) {
    if (!(v > 0.0) || !std::isfinite(v))
      error->all(FLERR, "create_ellipse_band: {} {} must be > 0 and finite", name, s);
  };
  finite_positive(a, "a", arg[1]);
  finite_positive(b, "b", arg[2]);
  finite_positive(dx, "dx", arg[6]);
  finite_positive(depth, "depth", arg[7]);
  if (!std::isfinite(xc) || !std::isfinite(yc) || !std::isfinite(th))
    error->all(FLERR, "create_ellipse_band: centre and angle must be finite");
  if (dx > 0.5 * std::min(a, b))
    error->all(FLERR, "create_ellipse_band: dx {} is more than half the smaller semi-axis", arg[6]);

  // candidates in the body frame, layer by layer: the inner parallel curve
  // at depth s is E(phi) - s n(phi); its arc length element is
  // (g - s a b / g^2) dphi with g = |E'(phi)|, where s kappa < 1. Beyond
  // the radius of curvature (deep layers at the tips of a slender ellipse)
  // the parallel curve folds back: those parts are left out and the rest
  // of each valid segment is spaced uniformly.
  constexpr int NPHI = 1 << 14;
  const double dphi = 2.0 * M_PI / NPHI;
  // layers at (k + 1/2) dx shallower than depth, and within the smaller
  // semi-axis (beyond it they would cross the centre)
  const double fit = std::min(ceil(depth / dx - 0.5 - 1e-9), ceil(std::min(a, b) / dx - 0.5 - 1e-9));
  if (fit < 1.0)
    error->all(FLERR, "create_ellipse_band: depth {} holds no layer (the first is at dx/2 = {})", arg[7],
               0.5 * dx);
  const int nlayer = (int) fit;
  std::vector<double> px, py, pdepth;
  for (int k = 0; k < nlayer; k++) {
    const double s = (k + 0.5) * dx;
    if (s >= std::min(a, b)) break;
    // from the tip of the major axis, where the curvature is largest: a
    // valid segment never wraps around it unless the whole curve is valid
    const double phi0 = a >= b ? 0.0 : 0.5 * M_PI;
    std::vector<double> len(NPHI + 1, 0.0);
    std::vector<char> ok(NPHI + 1, 0);
    for (int m = 0; m <= NPHI; m++) {
      const double phi = phi0 + m * dphi, c = cos(phi), sn = sin(phi);
      const double g = sqrt(a * a * sn * sn + b * b * c * c);
      ok[m] = s * a * b / (g * g * g) < 1.0 - 1e-9;
    }
    // valid segments [m0, m1]
    int m = 0;
    while (m < NPHI) {
      while (m < NPHI && !ok[m]) m++;
      if (m >= NPHI) break;
      const int m0 = m;
      while (m < NPHI && ok[m + 1]) m++;
      const int m1 = m;
      m++;
      std::vector<double> cum(m1 - m0 + 1, 0.0);
      for (int q = m0 + 1; q <= m1; q++) {
        const double phi = phi0 + (q - 0.5) * dphi, c = cos(phi), sn = sin(phi);
        const double g = sqrt(a * a * sn * sn + b * b * c * c);
        cum[q - m0] = cum[q - m0 - 1] + (g - s * a * b / (g * g)) * dphi;
      }
      const double total = cum.back();
      const int whole = m0 == 0 && m1 == NPHI;
      const int n = (int) lround(total / dx);
      if (n < 1) continue;
      // a closed curve: n points, staggered by half a spacing every other
      // layer; an open segment: n points centred in it
      const double step = total / n;
      const double shift = whole ? 0.5 * (k % 2) : 0.5;
      int q = m0;
      for (int j = 0; j < n; j++) {
        const double target = (j + shift) * step;
        while (q < m1 && cum[q + 1 - m0] < target) q++;
        const double l0 = cum[q - m0], l1 = q < m1 ? cum[q + 1 - m0] : l0;
        const double f = l1 > l0 ? (target - l0) / (l1 - l0) : 0.0;
        const double phi = phi0 + (q + f) * dphi, c = cos(phi), sn = sin(phi);
        const double g = sqrt(a * a * sn * sn + b * b * c * c);
        const double nx = b * c / g, ny = a * sn / g;
        px.push_back(a * c - s * nx);
        py.push_back(b * sn - s * ny);
        pdepth.push_back(s);
      }
    }
  }
  // keep a candidate only where its layer depth is its distance to the
  // surface (not inside a fold), and not within 0.7 dx of one kept (where
  // layers fold at slender tips they crowd; regular neighbours are about dx
  // apart)
  std::vector<int> keep;
  for (size_t i = 0; i < px.size(); i++) {
    double gx, gy;
    SPHEllipse::nearest_point(a, b, px[i], py[i], gx, gy);
    const double dist = sqrt((px[i] - gx) * (px[i] - gx) + (py[i] - gy) * (py[i] - gy));
    if (dist < pdepth[i] - 0.25 * dx) continue;
    bool close = false;
    for (int j : keep)
      if ((px[i] - px[j]) * (px[i] - px[j]) + (py[i] - py[j]) * (py[i] - py[j]) < 0.49 * dx * dx) {
        close = true;
        break;
      }
    if (!close) keep.push_back((int) i);
  }

  // place them: rotate, translate, wrap into the periodic box with the
  // image flags that unwrap them back to the ellipse
  const int nprev = atom->nlocal;
  const double c = cos(th), s = sin(th);
  const double *sublo = domain->sublo, *subhi = domain->subhi;
  for (int i : keep) {
    // z = 0 in 2d, as create_atoms places the fluid
    double x[3] = {xc + c * px[i] - s * py[i], yc + s * px[i] + c * py[i], 0.0};
    imageint image = ((imageint) IMGMAX << IMG2BITS) | ((imageint) IMGMAX << IMGBITS) | IMGMAX;
    domain->remap(x, image);
    if (x[0] < domain->boxlo[0] || x[0] >= domain->boxhi[0] || x[1] < domain->boxlo[1] ||
        x[1] >= domain->boxhi[1])
      error->all(FLERR, "create_ellipse_band: the ellipse leaves the box along a non-periodic direction");
    if (x[0] >= sublo[0] && x[0] < subhi[0] && x[1] >= sublo[1] && x[1] < subhi[1] && x[2] >= sublo[2] &&
        x[2] < subhi[2]) {
      atom->avec->create_atom(type, x);
      atom->image[atom->nlocal - 1] = image;
    }
  }
  if (!(domain->boxlo[2] <= 0.0 && 0.0 < domain->boxhi[2]))
    error->all(FLERR, "create_ellipse_band: the box must contain z = 0 (2d)");
  if (keep.empty()) error->all(FLERR, "create_ellipse_band: no particle fits the band");
  atom->data_fix_compute_variable(nprev, atom->nlocal);

  bigint nblocal = atom->nlocal, before = atom->natoms;
  MPI_Allreduce(&nblocal, &atom->natoms, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (atom->natoms < 0 || atom->natoms >= MAXBIGINT) error->all(FLERR, "Too many total atoms");
  if (atom->tag_enable) atom->tag_extend();
  atom->tag_check();
  if (atom->map_style != Atom::MAP_NONE) {
    atom->map_init();
    atom->map_set();
  }
  if (comm->me == 0)
    utils::logmesg(lmp, "create_ellipse_band: {} particles in {} layers (a = {}, b = {}, dx = {})\n",
                   atom->natoms - before, nlayer, a, b, dx);
}
