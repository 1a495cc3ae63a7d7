/* ----------------------------------------------------------------------
   SPH_SLIP package for LAMMPS: fix sph/slip
   See doc/fix_sph_slip.rst and METHOD section 3.
------------------------------------------------------------------------- */

#include "fix_sph_slip.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_sph_tvf.h"
#include "group.h"
#include "force.h"
#include "modify.h"
#include "pair_sph_tvf.h"
#include "sph_slip_compat.h"
#include "sph_slip_parse.h"
#include "update.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

constexpr double FixSPHSlip::RHO_FLOOR;    // C++11: odr-used by fmt

/* ----------------------------------------------------------------------
   fix ID group sph/slip plane px py pz nx ny nz [slip L|inf]
                        [velocity vx vy vz] [guard g]
   fix ID group sph/slip surface fixID [slip L|inf] [guard g]
   fix ID group sph/slip cylinder cx cy R [slip L|inf] [guard g]
   all forms: [navier gradient|traction]
------------------------------------------------------------------------- */

FixSPHSlip::FixSPHSlip(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), warned_bounded(0.0), slip(0.0), guard(0.5), traction(0), moving(0),
    cylinder(0), radius(0.0), surface_id(nullptr), surface(nullptr),
    hub(nullptr), pair(nullptr), warned(0), nbounded(0)
{
  slipsum[0] = slipsum[1] = 0.0;
  if (!atom->rho_flag) error->all(FLERR, "Fix sph/slip requires atom_style sph");
  for (int k = 0; k < 3; k++) point[k] = normal[k] = vwall[k] = center[k] = 0.0;
  stats[0] = stats[1] = stats[3] = 0.0;
  stats[2] = INFINITY;

  int have_geometry = 0;
  int iarg = 3;
  while (iarg < narg) {
    const char *key = arg[iarg];
    auto need = [&](int n) {
      if (iarg + n >= narg)
        error->all(FLERR, "Illegal fix sph/slip command: keyword {} needs {} value(s)", key, n);
    };
    if (strcmp(key, "plane") == 0) {
      need(6);
      for (int k = 0; k < 3; k++) {
        point[k] = SPHSlipParse::finite(FLERR, "Fix sph/slip", arg[iarg + 1 + k], lmp);
        normal[k] = SPHSlipParse::finite(FLERR, "Fix sph/slip", arg[iarg + 4 + k], lmp);
      }
      const double len = sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
      if (len == 0.0) error->all(FLERR, "Fix sph/slip: plane normal must not be zero");
      for (int k = 0; k < 3; k++) normal[k] /= len;
      if (domain->dimension == 2 && normal[2] != 0.0)
        error->all(FLERR, "Fix sph/slip: plane normal must lie in the xy plane in 2d");
      have_geometry = 1;
      iarg += 7;
    } else if (strcmp(key, "cylinder") == 0) {
      need(3);
      if (domain->dimension != 2) error->all(FLERR, "Fix sph/slip: cylinder is for 2d simulations");
      center[0] = SPHSlipParse::finite(FLERR, "Fix sph/slip", arg[iarg + 1], lmp);
      center[1] = SPHSlipParse::finite(FLERR, "Fix sph/slip", arg[iarg + 2], lmp);
      radius = SPHSlipParse::finite(FLERR, "Fix sph/slip", arg[iarg + 3], lmp);
      // (finite: SPHSlipParse::finite)
      if (!(radius > 0.0))
        error->all(FLERR, "Fix sph/slip: cylinder radius {} must be > 0 and finite", arg[iarg + 3]);
      cylinder = 1;
      have_geometry = 1;
      iarg += 4;
    } else if (strcmp(key, "navier") == 0) {
      need(1);
      if (strcmp(arg[iarg + 1], "gradient") == 0) traction = 0;
      else if (strcmp(arg[iarg + 1], "traction") == 0) traction = 1;
      else error->all(FLERR, "Fix sph/slip: navier {} must be gradient or traction", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(key, "surface") == 0) {
      need(1);
      surface_id = utils::strdup(arg[iarg + 1]);
      have_geometry = 1;
      iarg += 2;
    } else if (strcmp(key, "slip") == 0) {
      need(1);
      if (strcmp(arg[iarg + 1], "inf") == 0) slip = INFINITY;
      else {
        slip = SPHSlipParse::finite(FLERR, "Fix sph/slip", arg[iarg + 1], lmp);
        if (slip < 0.0) error->all(FLERR, "Fix sph/slip: slip length {} must be >= 0", arg[iarg + 1]);
      }
      iarg += 2;
    } else if (strcmp(key, "velocity") == 0) {
      need(3);
      for (int k = 0; k < 3; k++) vwall[k] = SPHSlipParse::finite(FLERR, "Fix sph/slip", arg[iarg + 1 + k], lmp);
      moving = 1;
      iarg += 4;
    } else if (strcmp(key, "guard") == 0) {
      need(1);
      guard = SPHSlipParse::finite(FLERR, "Fix sph/slip", arg[iarg + 1], lmp);
      if (guard < 0.0) error->all(FLERR, "Fix sph/slip: guard {} must be >= 0 (0 = off)", arg[iarg + 1]);
      iarg += 2;
    } else
      error->all(FLERR, "Illegal fix sph/slip command: unknown keyword {}", key);
  }
  if (!have_geometry) error->all(FLERR, "Fix sph/slip needs a plane, cylinder or surface keyword");
  if ((surface_id != nullptr) + cylinder + (normal[0] != 0.0 || normal[1] != 0.0 || normal[2] != 0.0) > 1)
    error->all(FLERR, "Fix sph/slip: plane, cylinder and surface exclude each other");
  if (cylinder && moving) error->all(FLERR, "Fix sph/slip: velocity is for plane walls, not a cylinder");
  // the circle is taken as it is: no periodic image
  if (cylinder) {
    const double *lo = domain->boxlo, *hi = domain->boxhi;
    if (center[0] - radius < lo[0] || center[0] + radius > hi[0] || center[1] - radius < lo[1] ||
        center[1] + radius > hi[1])
      error->all(FLERR, "Fix sph/slip: cylinder {} {} {} must lie inside the box", center[0], center[1],
                 radius);
  }
  if (surface_id && moving)
    error->all(FLERR, "Fix sph/slip: velocity is for plane walls; a surface fix moves its own particles");
  if (moving && domain->dimension == 2 && vwall[2] != 0.0)
    error->all(FLERR, "Fix sph/slip: wall velocity z component {} must be 0 in 2d", vwall[2]);
  if (moving) {
    const double vn = vwall[0] * normal[0] + vwall[1] * normal[1] + vwall[2] * normal[2];
    if (fabs(vn) > 1e-12 * (fabs(vwall[0]) + fabs(vwall[1]) + fabs(vwall[2])))
      error->all(FLERR, "Fix sph/slip: a plane wall can only move along itself (velocity . normal = {})", vn);
    time_integrate = 1;
  }

  vector_flag = 1;
  size_vector = 7;
  global_freq = 1;
  extvector = 0;
}

FixSPHSlip::~FixSPHSlip()
{
  delete[] surface_id;
}

int FixSPHSlip::setmask()
{
  return moving ? INITIAL_INTEGRATE : 0;
}

/* ---------------------------------------------------------------------- */

void FixSPHSlip::init()
{
  hub = FixSPHTVF::find(lmp, "Fix sph/slip");
  pair = dynamic_cast<PairSPHTVF *>(force->pair_match("^sph/tvf", 0));
  if (!pair) error->all(FLERR, "Fix sph/slip requires pair_style sph/tvf");

  // the boundary group must not contain fluid atoms
  if (FixSPHTVF::groups_share_atoms(lmp, groupbit, hub->groupbit))
    error->all(FLERR, "Fix sph/slip {}: group {} also has atoms of the fluid integrator fix sph/tvf {}",
               id, group->names[igroup], hub->id);

  // one boundary condition per atom: two fixes would overwrite each other's
  // artificial velocity and density
  for (int i = 0; i < modify->nfix; i++) {
    Fix *f = modify->fix[i];
    if (f == this || strcmp(f->style, "sph/slip") != 0) continue;
    if (FixSPHTVF::groups_share_atoms(lmp, groupbit, f->groupbit))
      error->all(FLERR, "Fix sph/slip {}: atoms of group {} are also in fix sph/slip {} (group {})",
                 id, group->names[igroup], f->id, group->names[f->igroup]);
  }
  // the guard raises d_E to g h; beyond the kernel's reach no fluid
  // neighbour is that far and every particle would be guarded
  if (guard * pair->kernel.h > pair->kernel.cut)
    error->all(FLERR,
               "Fix sph/slip {}: guard {} must be <= {:.4g}: d_E = g h = {:.4g} is beyond the "
               "kernel support",
               id, guard, pair->kernel.cut / pair->kernel.h, guard * pair->kernel.h);

  surface = this;
  if (surface_id) {
    int ifix = modify->find_fix(surface_id);
    if (ifix < 0) error->all(FLERR, "Fix sph/slip: surface fix {} does not exist", surface_id);
    surface = dynamic_cast<SPHSurface *>(modify->fix[ifix]);
    if (!surface)
      error->all(FLERR, "Fix sph/slip: fix {} ({}) does not describe a surface", surface_id,
                 modify->fix[ifix]->style);
  }
  // no neighbour list of its own: fix sph/tvf sums over the fluid
  // neighbours of every boundary atom on the pair style's half list
  // (FixSPHTVF::boundary_sums)

  // a moving wall's particles carry its velocity from the first force on
  if (moving) {
    double **v = atom->v;
    int *mask = atom->mask;
    for (int i = 0; i < atom->nlocal; i++)
      if (mask[i] & groupbit) v[i][0] = vwall[0], v[i][1] = vwall[1], v[i][2] = vwall[2];
  }
}

void FixSPHSlip::setup(int /*vflag*/)
{
  check_geometry();
  // a wall at rest (or moving with keyword velocity) whose atoms were given
  // another velocity: the continuity term would use the atoms' velocity,
  // the slip condition the wall's
  if (surface != this) return;
  double **v = atom->v, dvmax = 0.0, all;
  int *mask = atom->mask;
  for (int i = 0; i < atom->nlocal; i++)
    if (mask[i] & groupbit)
      for (int k = 0; k < 3; k++) {
        const double dv = fabs(v[i][k] - vwall[k]);
        if (!(dv <= dvmax)) dvmax = std::isnan(dv) ? INFINITY : dv;    // NaN counts
      }
  MPI_Allreduce(&dvmax, &all, 1, MPI_DOUBLE, MPI_MAX, world);
  if (all != 0.0)
    error->all(FLERR,
               "Fix sph/slip {}: group {} atoms move {:.4g} off the wall's velocity {} {} {}; "
               "set their velocity to the wall's (keyword velocity moves a plane wall)",
               id, group->names[igroup], all, vwall[0], vwall[1], vwall[2]);
}

/* ----------------------------------------------------------------------
   boundary particles must sit inside the solid and the band must be as
   thick as the kernel reaches
------------------------------------------------------------------------- */

void FixSPHSlip::check_geometry()
{
  double **x = atom->x;
  int *mask = atom->mask, *type = atom->type;
  const double h = pair->kernel.h;
  double n[3], xg[3], vg[3], ag[3], depth, dmin = INFINITY, dmax = -INFINITY, m = 0.0;
  bigint count = 0;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    surface->surface_point(i, x[i], n, xg, depth, vg, ag);
    dmin = MIN(dmin, depth);
    dmax = MAX(dmax, depth);
    m = atom->mass[type[i]];
    count++;
  }
  double gmin, gmax, gm;
  bigint gcount;
  MPI_Allreduce(&dmin, &gmin, 1, MPI_DOUBLE, MPI_MIN, world);
  MPI_Allreduce(&dmax, &gmax, 1, MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(&m, &gm, 1, MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(&count, &gcount, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (gcount == 0) error->all(FLERR, "Fix sph/slip {}: group {} is empty", id, group->names[igroup]);
  if (gmin < -1e-8 * h)
    error->all(FLERR,
               "Fix sph/slip {}: a boundary particle lies {:.4g} on the fluid side of its surface",
               id, -gmin);
  // lattice spacing from the particle volume m / rho0
  const double spacing = pow(gm / pair->eos.rho0, 1.0 / domain->dimension);
  if (gmax < pair->kernel.cut - 1.01 * spacing && comm->me == 0 && !warned) {
    error->warning(FLERR,
                   "Fix sph/slip {}: the boundary band is {:.4g} deep but the kernel reaches {:.4g}: "
                   "fluid near the wall sees a truncated kernel; add boundary layers",
                   id, gmax + 0.5 * spacing, pair->kernel.cut);
    warned = 1;
  }
}

/* ----------------------------------------------------------------------
   a moving plane wall: its particles translate with it
------------------------------------------------------------------------- */

void FixSPHSlip::initial_integrate(int /*vflag*/)
{
  double **x = atom->x, **v = atom->v;
  int *mask = atom->mask;
  const double dt = update->dt;
  for (int i = 0; i < atom->nlocal; i++)
    if (mask[i] & groupbit)
      for (int k = 0; k < 3; k++) {
        v[i][k] = vwall[k];
        x[i][k] += dt * vwall[k];
      }
}

/* ---------------------------------------------------------------------- */

void FixSPHSlip::surface_point(int, const double *x, double *n, double *xg, double &depth,
                               double *vg, double *ag)
{
  if (cylinder) {    // fluid inside: the normal points to the axis
    const double rx = x[0] - center[0], ry = x[1] - center[1];
    const double r = sqrt(rx * rx + ry * ry);
    const double ux = r > 0.0 ? rx / r : 1.0, uy = r > 0.0 ? ry / r : 0.0;
    n[0] = -ux;
    n[1] = -uy;
    xg[0] = center[0] + radius * ux;
    xg[1] = center[1] + radius * uy;
    n[2] = 0.0;
    xg[2] = x[2];
    depth = r - radius;
    for (int k = 0; k < 3; k++) vg[k] = ag[k] = 0.0;
    return;
  }
  depth = (point[0] - x[0]) * normal[0] + (point[1] - x[1]) * normal[1] + (point[2] - x[2]) * normal[2];
  for (int k = 0; k < 3; k++) {
    n[k] = normal[k];
    xg[k] = x[k] + depth * normal[k];
    vg[k] = vwall[k];
    ag[k] = 0.0;
  }
}

/* ----------------------------------------------------------------------
   METHOD section 3, per boundary particle i:
     E: Shepard averages of x and v over the fluid neighbours
     v_i^t = (L - d_i)/(L + d_E) v_E^t + (d_E + d_i)/(L + d_E) v_G^t
     v_i^n = -(d_i/d_E)(v_E^n - v_G^n) + v_G^n
     p_i = [sum p_f W + (g - a_i) . sum rho_f (x_i - x_f) W] / sum W
------------------------------------------------------------------------- */

void FixSPHSlip::update_boundary()
{
  double **x = atom->x, **v = atom->v, **vaux = hub->vaux;
  double *rho = atom->rho;
  int *mask = atom->mask;
  const SPHKernel::Kernel &kernel = pair->kernel;
  const SPHSlip::EOS &eos = pair->eos;
  // guard 0 (off) still keeps d_E positive: E on the solid side would
  // divide by zero (1e-6 h: the run then fails as without a guard, finitely)
  const double dEmin = MAX(guard, 1e-6) * kernel.h;
  const double *g = hub->gravity;
  const int freeslip = std::isinf(slip);
  double nactive = 0.0, nguard = 0.0, dEseen = INFINITY, depthmax = 0.0;
  double sus = 0.0, sws = 0.0;

  // the sums over the fluid neighbours within the cutoff (bsum, fix sph/tvf)
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double *xi = x[i];
    const double *bs = hub->bsum[i];
    const double sw = bs[FixSPHTVF::BS_W], sp = bs[FixSPHTVF::BS_P];
    const double *sd = bs + FixSPHTVF::BS_D, *sv = bs + FixSPHTVF::BS_V, *sr = bs + FixSPHTVF::BS_R;
    if (sw == 0.0) {    // no fluid neighbour: takes part in nothing
      for (int k = 0; k < 3; k++) vaux[i][k] = v[i][k];
      rho[i] = eos.rho0;
      continue;
    }
    nactive += 1.0;
    double n[3], xg[3], vg[3], ag[3], depth;
    surface->surface_point(i, xi, n, xg, depth, vg, ag);
    depthmax = MAX(depthmax, depth);
    const double inv = 1.0 / sw;
    double dE = 0.0, vEn = 0.0, vGn = 0.0, vE[3];
    for (int k = 0; k < 3; k++) {
      dE += (xi[k] - sd[k] * inv - xg[k]) * n[k];
      vE[k] = sv[k] * inv;
      vEn += vE[k] * n[k];
      vGn += vg[k] * n[k];
    }
    dEseen = MIN(dEseen, dE);
    if (dE < dEmin) {
      dE = dEmin;
      nguard += 1.0;
    }
    if (!traction) {
      double ct, cg;    // tangential weights of v_E and v_G
      if (freeslip) ct = 1.0, cg = 0.0;
      else ct = (slip - depth) / (slip + dE), cg = (dE + depth) / (slip + dE);
      const double vn = -(depth / dE) * (vEn - vGn) + vGn;
      // slip velocity at G: the Navier profile between E and the surface,
      // u(0) - v_G = L/(L + d_E) (v_E - v_G) (tangential; v_E - v_G free slip)
      const double cs = freeslip ? 1.0 : slip / (slip + dE);
      const double ut = (vE[1] - vg[1]) * n[0] - (vE[0] - vg[0]) * n[1];    // . t, t = (-n_y, n_x)
      const double ws = slip_weight(depth, surface->curvature(i));
      sus += ws * cs * ut;
      sws += ws;
      for (int k = 0; k < 3; k++)
        vaux[i][k] = ct * (vE[k] - vEn * n[k]) + cg * (vg[k] - vGn * n[k]) + vn * n[k];
    } else {
      // traction form: w = v - V_rigid, the fluid velocity relative to the
      // solid's rigid motion V_rigid(x) = v_G + omega z x (x - G), obeys
      // w_s = L (dw_t/dn - kappa w_s) at G (the shear traction of a rigid
      // surface of curvature kappa); linear in the normal distance between
      // i and E: w_i = (L - d_i q)/(L + d_E q) w_E^t - (d_i/d_E) w_E^n,
      // q = 1 + kappa L (free slip: (1 - d_i kappa)/(1 + d_E kappa))
      const double om = surface->spin(), kap = surface->curvature(i);
      double wE[3], ri[3];
      const double eE[3] = {xi[0] - sd[0] * inv - xg[0], xi[1] - sd[1] * inv - xg[1], 0.0};
      for (int k = 0; k < 3; k++) ri[k] = xi[k] - xg[k];
      wE[0] = vE[0] - vg[0] + om * eE[1];
      wE[1] = vE[1] - vg[1] - om * eE[0];
      wE[2] = vE[2] - vg[2];
      const double wEn = wE[0] * n[0] + wE[1] * n[1] + wE[2] * n[2];
      double ct, cs;    // w_i^t / w_E^t and w_s / w_E^t
      if (freeslip) {
        ct = (1.0 - depth * kap) / (1.0 + dE * kap);
        cs = 1.0 / (1.0 + dE * kap);
      } else {
        const double q = 1.0 + kap * slip, den = slip + dE * q;
        ct = (slip - depth * q) / den;
        cs = slip / den;
      }
      const double cn = -depth / dE;
      const double ut = wE[1] * n[0] - wE[0] * n[1];
      const double ws = slip_weight(depth, kap);
      sus += ws * cs * ut;
      sws += ws;
      const double vr[3] = {vg[0] - om * ri[1], vg[1] + om * ri[0], vg[2]};
      for (int k = 0; k < 3; k++) vaux[i][k] = vr[k] + ct * (wE[k] - wEn * n[k]) + cn * wEn * n[k];
    }
    double p = sp;
    for (int k = 0; k < 3; k++) p += (g[k] - ag[k]) * sr[k];
    // a strong pull (g - a_i away from the fluid, or fluid in tension) can
    // extrapolate a density <= 0, which no particle volume can have: bounded
    // (never in a healthy run, where boundary densities stay within a few %)
    // and reported by the health check
    const double r = eos.density(p * inv), rmin = RHO_FLOOR * eos.rho0;
    if (!(r < rmin)) rho[i] = r;    // a NaN goes on, to fix sph/tvf's non-finite stop
    else {
      rho[i] = rmin;
      nbounded++;
    }
  }
  slipsum[0] = sus;
  slipsum[1] = sws;
  stats[0] = nactive;
  stats[1] = nguard;
  stats[2] = dEseen;
  stats[3] = depthmax;
}

/* ----------------------------------------------------------------------
   weight of a particle's slip estimate in the surface mean: the surface
   length it stands for, over the band's layers. A layer at depth d parallel
   to a surface of curvature kappa holds (1 - d kappa) particles per unit
   length of the surface for each unit of its own length, so each counts
   1/(1 - d kappa) (a body-fitted band: uniform per unit of surface, as the
   circulation integral needs); shallow layers, whose E is best defined,
   count more, by the kernel at the depth. Independent of the fluid's
   positions (a Shepard-sum weight leans towards convex tips).
------------------------------------------------------------------------- */

double FixSPHSlip::slip_weight(double depth, double kappa) const
{
  const double shrink = 1.0 - depth * kappa;
  return pair->kernel.W(depth) / (shrink > 0.1 ? shrink : 0.1);
}

bigint FixSPHSlip::take_bounded()
{
  bigint all;
  MPI_Allreduce(&nbounded, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  nbounded = 0;
  return all;
}

/* ----------------------------------------------------------------------
   global vector: active boundary particles, particles whose d_E was
   raised to the guard, smallest d_E before the guard, deepest particle;
   force of the fluid (and any contact) on the particles, x and y, and for a
   cylinder its torque about the axis, the pair forces taken at the pair
   midpoints as for a body (pair sph/tvf's lever torque, 2D)
------------------------------------------------------------------------- */

double FixSPHSlip::compute_vector(int n)
{
  double out = 0.0;
  if (n <= 1) MPI_Allreduce(&stats[n], &out, 1, MPI_DOUBLE, MPI_SUM, world);
  else if (n == 2) MPI_Allreduce(&stats[2], &out, 1, MPI_DOUBLE, MPI_MIN, world);
  else if (n == 3) MPI_Allreduce(&stats[3], &out, 1, MPI_DOUBLE, MPI_MAX, world);
  else {
    if (n == 6 && (!cylinder || !pair)) return 0.0;
    double **x = atom->x, **f = atom->f, loc = 0.0;
    int *mask = atom->mask;
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      if (n == 4) loc += f[i][0];
      else if (n == 5) loc += f[i][1];
      else
        loc += (x[i][0] - center[0]) * f[i][1] - (x[i][1] - center[1]) * f[i][0] + pair->lever_torque(i);
    }
    MPI_Allreduce(&loc, &out, 1, MPI_DOUBLE, MPI_SUM, world);
  }
  return out;
}
