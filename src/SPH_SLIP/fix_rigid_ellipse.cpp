/* ----------------------------------------------------------------------
   SPH_SLIP package for LAMMPS: fix rigid/ellipse
   See doc/fix_rigid_ellipse.rst and METHOD section 4.
------------------------------------------------------------------------- */

#include "fix_rigid_ellipse.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_sph_slip.h"
#include "fix_sph_tvf.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "pair_sph_tvf.h"
#include "sph_ellipse.h"
#include "sph_slip_compat.h"
#include "sph_slip_parse.h"
#include "update.h"

#include <cmath>
#include <vector>
#include <string>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr int NBODY = 7;    // r'(2), G'(2), n'(2), depth
// first value of a layout-2 global restart record (layout 1 began with the
// body's x centre, never this)
static constexpr double RESTART_TAG = -7.25e301;

/* ----------------------------------------------------------------------
   fix ID group rigid/ellipse a b xc yc theta_deg [rho_s v] [bodyforce yes|no]
       [repulsion yes|no] [wall/sph yes|no] [cm v] [eps v] [dr v] [umax v]
       [vx v] [vy v] [omega v] [force fx fy] [torque/correct yes|no]
------------------------------------------------------------------------- */

FixRigidEllipse::FixRigidEllipse(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), rho_s(-1.0), bodyforce(1), cm_given(-1.0), eps(1e-4), drep(-1.0),
    umax_given(-1.0), cm(0.0), repulsion_on(1), repulsion_active(0), wallsph_on(1),
    wallsph_active(0), dtv(0.0), dtf(0.0), body_set(0), nbody(0), start_checked(0), restored(0),
    torque_correction(1), tcorr(0.0), perimeter(0.0), pair(nullptr), body(nullptr), hub(nullptr),
    slipfix(nullptr)
{
  if (domain->dimension != 2) error->all(FLERR, "Fix rigid/ellipse requires a 2d simulation");
  // periodic images are taken axis by axis (set_body_coords, fluid_inside)
  if (domain->triclinic) error->all(FLERR, "Fix rigid/ellipse requires an orthogonal box");
  if (narg < 8) error->all(FLERR, "Illegal fix rigid/ellipse command: expected a b xc yc theta");
  a = SPHSlipParse::finite(FLERR, "Fix rigid/ellipse", arg[3], lmp);
  b = SPHSlipParse::finite(FLERR, "Fix rigid/ellipse", arg[4], lmp);
  xc[0] = SPHSlipParse::finite(FLERR, "Fix rigid/ellipse", arg[5], lmp);
  xc[1] = SPHSlipParse::finite(FLERR, "Fix rigid/ellipse", arg[6], lmp);
  theta = SPHSlipParse::finite(FLERR, "Fix rigid/ellipse", arg[7], lmp) * M_PI / 180.0;
  if (a <= 0.0 || b <= 0.0) error->all(FLERR, "Fix rigid/ellipse: semi-axes {} {} must be > 0", arg[3], arg[4]);

  vc[0] = vc[1] = omega = 0.0;
  fext[0] = fext[1] = 0.0;
  int iarg = 8;
  while (iarg < narg) {
    const char *key = arg[iarg];
    if (iarg + 1 >= narg) error->all(FLERR, "Illegal fix rigid/ellipse command: {} needs a value", key);
    const char *val = arg[iarg + 1];
    auto yesno = [&]() {
      const int flag = SPHSlipCompat::yes_no(val);
      if (flag < 0) error->all(FLERR, "Fix rigid/ellipse: {} must be yes or no, not {}", key, val);
      return flag;
    };
    auto positive = [&]() {
      double x = SPHSlipParse::finite(FLERR, "Fix rigid/ellipse", val, lmp);
      if (x <= 0.0) error->all(FLERR, "Fix rigid/ellipse: {} {} must be > 0", key, val);
      return x;
    };
    if (strcmp(key, "rho_s") == 0) rho_s = positive();
    else if (strcmp(key, "bodyforce") == 0) bodyforce = yesno();
    else if (strcmp(key, "repulsion") == 0) repulsion_on = yesno();
    else if (strcmp(key, "wall/sph") == 0) wallsph_on = yesno();
    else if (strcmp(key, "cm") == 0) cm_given = positive();
    else if (strcmp(key, "eps") == 0) eps = positive();
    else if (strcmp(key, "dr") == 0) drep = positive();
    else if (strcmp(key, "umax") == 0) umax_given = positive();
    else if (strcmp(key, "torque/correct") == 0) torque_correction = yesno();
    else if (strcmp(key, "omega") == 0) omega = SPHSlipParse::finite(FLERR, "Fix rigid/ellipse", val, lmp);
    else if (strcmp(key, "vx") == 0) vc[0] = SPHSlipParse::finite(FLERR, "Fix rigid/ellipse", val, lmp);
    else if (strcmp(key, "vy") == 0) vc[1] = SPHSlipParse::finite(FLERR, "Fix rigid/ellipse", val, lmp);
    else if (strcmp(key, "force") == 0) {
      if (iarg + 2 >= narg) error->all(FLERR, "Illegal fix rigid/ellipse command: force needs fx fy");
      fext[0] = SPHSlipParse::finite(FLERR, "Fix rigid/ellipse", arg[iarg + 1], lmp);
      fext[1] = SPHSlipParse::finite(FLERR, "Fix rigid/ellipse", arg[iarg + 2], lmp);
      iarg += 3;
      continue;
    }
    else error->all(FLERR, "Illegal fix rigid/ellipse command: unknown keyword {}", key);
    iarg += 2;
  }

  cmd_state[0] = xc[0];
  cmd_state[1] = xc[1];
  cmd_state[2] = theta;
  fsum[0] = fsum[1] = tsum = fwall[0] = fwall[1] = twall = 0.0;
  acc[0] = acc[1] = alpha = 0.0;
  gap[0] = gap[1] = gapmin = INFINITY;
  check_every = 0;
  spacing = 0.0;
  warned_overlap = 0.0;
  warned_inside = 0.0;
  mass = inertia = 0.0;

  time_integrate = 1;
  restart_global = 1;
  restart_peratom = 1;
  vector_flag = 1;
  size_vector = 14;
  global_freq = 1;
  extvector = 0;
  maxexchange = NBODY;
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
}

FixRigidEllipse::~FixRigidEllipse()
{
  // force is gone (nullptr) when LAMMPS itself shuts down
  if (force)
    if (auto p = dynamic_cast<PairSPHTVF *>(force->pair_match("^sph/tvf", 0))) p->forget_contact(&contact);
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(body);
}

int FixRigidEllipse::setmask()
{
  return INITIAL_INTEGRATE | POST_FORCE | FINAL_INTEGRATE | END_OF_STEP;
}

/* ---------------------------------------------------------------------- */

void FixRigidEllipse::init()
{
  hub = FixSPHTVF::find(lmp, "Fix rigid/ellipse");
  // one health-check setting for the package: fix sph/tvf's
  check_every = hub->check_interval();
  nevery = check_every > 0 ? check_every : 1;
  warned_overlap = 0.0;
  warned_inside = 0.0;
  pair = dynamic_cast<PairSPHTVF *>(force->pair_match("^sph/tvf", 0));
  if (!pair) error->all(FLERR, "Fix rigid/ellipse requires pair_style sph/tvf");

  // the body's surface needs its own fix sph/slip ... surface ID
  walls.clear();
  int has_slip = 0, wallbits = 0;
  for (int i = 0; i < modify->nfix; i++) {
    Fix *f = modify->fix[i];
    if (strcmp(f->style, "sph/slip") == 0) {
      auto s = dynamic_cast<FixSPHSlip *>(f);
      if (s->surface_fix() && strcmp(s->surface_fix(), id) == 0) {
        has_slip = 1;
        slipfix = s;
        if (s->igroup != igroup)
          error->all(FLERR, "Fix rigid/ellipse {}: its fix sph/slip {} must use the same group", id,
                     s->id);
      }
      Wall w;
      if (s->plane(w.point, w.normal)) {
        walls.push_back(w);
        wallbits |= s->groupbit;
      }
    }
    if (f != this && strcmp(f->style, "rigid/ellipse") == 0 &&
        FixSPHTVF::groups_share_atoms(lmp, groupbit, f->groupbit))
      error->all(FLERR, "Fix rigid/ellipse {}: group overlaps that of fix {}", id, f->id);
  }
  if (!has_slip)
    error->all(FLERR, "Fix rigid/ellipse {} needs a fix sph/slip on its group with 'surface {}'", id, id);

  contact = SPHContact();
  if (wallsph_on && wallbits) {
    contact.body = groupbit;
    contact.walls = wallbits;    // near until post_force knows the gaps
  }

  if (rho_s < 0.0) rho_s = pair->eos.rho0;    // neutrally buoyant
  mass = rho_s * M_PI * a * b;
  eta_fluid = pair->max_viscosity();
  // Ramanujan's perimeter of the ellipse
  const double hq = (a - b) * (a - b) / ((a + b) * (a + b));
  perimeter = M_PI * (a + b) * (1.0 + 3.0 * hq / (10.0 + sqrt(4.0 - 3.0 * hq)));
  inertia = mass * (a * a + b * b) / 4.0;

  // the lattice spacing m / rho0 of the body's particles: the default
  // repulsion range, and the tolerance of the fluid-inside check
  {
    double m = 0.0, gm;
    for (int i = 0; i < atom->nlocal; i++)
      if (atom->mask[i] & groupbit) m = atom->mass[atom->type[i]];
    MPI_Allreduce(&m, &gm, 1, MPI_DOUBLE, MPI_MAX, world);
    spacing = sqrt(gm / pair->eos.rho0);
  }
  if (drep < 0.0) drep = spacing;
  // characteristic force C_m = M U_max^2 / (2a); U_max given or the no-slip
  // centreline velocity |g| d^2 / (2 nu) of the channel between the walls
  double umax = umax_given;
  if (umax < 0.0) {
    const double *g = hub->gravity;
    const double gabs = sqrt(g[0] * g[0] + g[1] * g[1]);
    double d = 0.0;
    if (walls.size() >= 2) {
      const double *p0 = walls[0].point, *p1 = walls[1].point, *n0 = walls[0].normal;
      d = 0.5 * fabs((p1[0] - p0[0]) * n0[0] + (p1[1] - p0[1]) * n0[1]);
    }
    const double nu = pair->max_viscosity() / pair->eos.rho0;
    umax = (gabs > 0.0 && d > 0.0) ? gabs * d * d / (2.0 * nu) : 0.0;
    if (umax == 0.0 && repulsion_on && !walls.empty() && cm_given < 0.0)
      error->all(FLERR,
                 "Fix rigid/ellipse {}: cannot derive U_max (no body force or fewer than two walls): "
                 "give umax or cm",
                 id);
  }
  cm = cm_given > 0.0 ? cm_given : mass * umax * umax / (2.0 * a);

  dtv = update->dt;
  dtf = 0.5 * update->dt;
  if (!body_set) set_body_coords();
}

void FixRigidEllipse::reset_dt()
{
  dtv = update->dt;
  dtf = 0.5 * update->dt;
}

/* ----------------------------------------------------------------------
   body-frame coordinates of the particles, their nearest surface point,
   normal and depth (constant in the body frame)
------------------------------------------------------------------------- */

void FixRigidEllipse::set_body_coords()
{
  double **x = atom->x;
  int *mask = atom->mask;
  imageint *image = atom->image;
  const double c = cos(theta), s = sin(theta);
  int outside = 0;
  bigint count = 0;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    double u[3];
    domain->unmap(x[i], image[i], u);
    // a body created across a periodic boundary: take each atom's image
    // nearest to the centre and set its image flags to match, so that the
    // unwrapped positions of place_particles() form one rigid body
    double dr[2] = {u[0] - xc[0], u[1] - xc[1]};
    imageint shift[2] = {0, 0};
    for (int k = 0; k < 2; k++)
      if (domain->periodicity[k]) {
        shift[k] = static_cast<imageint>(std::round(dr[k] / domain->prd[k]));
        dr[k] -= domain->prd[k] * shift[k];
      }
    if (shift[0] || shift[1]) {
      const imageint ix = (image[i] & IMGMASK) - IMGMAX - shift[0];
      const imageint iy = (image[i] >> IMGBITS & IMGMASK) - IMGMAX - shift[1];
      const imageint iz = (image[i] >> IMG2BITS) - IMGMAX;
      image[i] = ((iz + IMGMAX) & IMGMASK) << IMG2BITS | ((iy + IMGMAX) & IMGMASK) << IMGBITS |
          ((ix + IMGMAX) & IMGMASK);
    }
    const double dx = dr[0], dy = dr[1];
    const double px = c * dx + s * dy, py = -s * dx + c * dy;
    if ((px / a) * (px / a) + (py / b) * (py / b) > 1.0 + 1e-9) outside++;
    double gx, gy;
    SPHEllipse::nearest_point(a, b, px, py, gx, gy);
    double nx = gx / (a * a), ny = gy / (b * b);
    const double len = sqrt(nx * nx + ny * ny);
    nx /= len;
    ny /= len;
    double *bd = body[i];
    bd[0] = px;
    bd[1] = py;
    bd[2] = gx;
    bd[3] = gy;
    bd[4] = nx;
    bd[5] = ny;
    bd[6] = (gx - px) * nx + (gy - py) * ny;
    count++;
  }
  int anyout;
  bigint total;
  MPI_Allreduce(&outside, &anyout, 1, MPI_INT, MPI_SUM, world);
  MPI_Allreduce(&count, &total, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (total == 0) error->all(FLERR, "Fix rigid/ellipse {}: group {} is empty", id, group->names[igroup]);
  if (anyout)
    error->all(FLERR, "Fix rigid/ellipse {}: {} particles lie outside the declared ellipse a={} b={}", id,
               anyout, a, b);
  nbody = total;
  body_set = 1;
}

/* ----------------------------------------------------------------------
   rigid placement: x = X + R r', v = U + Omega x (R r'); unwrapped centre,
   each atom keeps its image flags
------------------------------------------------------------------------- */

void FixRigidEllipse::place_particles()
{
  double **x = atom->x, **v = atom->v;
  int *mask = atom->mask;
  imageint *image = atom->image;
  const double c = cos(theta), s = sin(theta);
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double *bd = body[i];
    const double rx = c * bd[0] - s * bd[1], ry = s * bd[0] + c * bd[1];
    double u[3];
    domain->unmap(x[i], image[i], u);
    x[i][0] += xc[0] + rx - u[0];
    x[i][1] += xc[1] + ry - u[1];
    v[i][0] = vc[0] - omega * ry;
    v[i][1] = vc[1] + omega * rx;
    v[i][2] = 0.0;
  }
}

void FixRigidEllipse::surface_point(int i, const double *x, double *n, double *xg, double &depth,
                                    double *vg, double *ag)
{
  const double c = cos(theta), s = sin(theta);
  const double *bd = body[i];
  const double gx = c * bd[2] - s * bd[3], gy = s * bd[2] + c * bd[3];    // G - X
  const double rx = c * bd[0] - s * bd[1], ry = s * bd[0] + c * bd[1];    // x - X
  n[0] = c * bd[4] - s * bd[5];
  n[1] = s * bd[4] + c * bd[5];
  n[2] = 0.0;
  xg[0] = x[0] + gx - rx;
  xg[1] = x[1] + gy - ry;
  xg[2] = x[2];
  depth = bd[6];
  vg[0] = vc[0] - omega * gy;
  vg[1] = vc[1] + omega * gx;
  vg[2] = 0.0;
  ag[0] = acc[0] - alpha * gy - omega * omega * gx;
  ag[1] = acc[1] + alpha * gx - omega * omega * gy;
  ag[2] = 0.0;
}

double FixRigidEllipse::curvature(int i) const
{
  return SPHEllipse::curvature(a, b, body[i][2], body[i][3]);
}

/* ---------------------------------------------------------------------- */

void FixRigidEllipse::setup(int vflag)
{
  // the mass, inertia and body frame belong to the atoms the body was set
  // up with (nbody 0: restarted, the count is taken here once)
  bigint count = 0, total;
  for (int i = 0; i < atom->nlocal; i++)
    if (atom->mask[i] & groupbit) count++;
  MPI_Allreduce(&count, &total, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  if (nbody == 0) nbody = total;
  if (total != nbody)
    error->all(FLERR,
               "Fix rigid/ellipse {}: the body had {} atoms and has {} now: atoms of group {} were "
               "deleted or added between runs; define the body anew",
               id, nbody, total, group->names[igroup]);
  // fluid inside the declared ellipse from the start: the ellipse is larger
  // than the particle band cut for it (or the fluid was not cut out); later
  // runs leave it to the health check (fluid that crossed during a run)
  if (!start_checked && !restored) {
    double deepest;
    const bigint inside = fluid_inside(deepest);
    if (inside > 0)
      error->all(FLERR,
                 "Fix rigid/ellipse {}: {} fluid atom(s) up to {:.4g} inside the ellipse a={} b={}: "
                 "delete the fluid inside it, or declare the ellipse of the particle band",
                 id, inside, deepest, a, b);
  }
  start_checked = 1;
  // gap check at the start, then forces and particle velocities
  wall_repulsion();
  for (int w = 0; w < (int) walls.size() && w < 2; w++) {
    if (gap[w] < 0.0)
      error->all(FLERR, "Fix rigid/ellipse {}: the ellipse overlaps a wall (gap {:.4g})", id, gap[w]);
    // starting inside the range, the stiff repulsion does its whole work at
    // once (measured: a gap of 0.56 dr throws the body past the sound speed)
    if (repulsion_on && gap[w] < drep && comm->me == 0)
      error->warning(FLERR,
                     "Fix rigid/ellipse {}: the ellipse starts {:.4g} from a wall, inside the "
                     "repulsion range dr = {:.4g}",
                     id, gap[w], drep);
  }
  // after a restart keep the stored accelerations of the last step (the
  // setup force differs from it: velocities are at the full step now), as
  // fix sph/tvf does for the fluid, so the run continues as if uninterrupted
  if (!restored) post_force(vflag);
  restored = 0;
  place_particles();
}

void FixRigidEllipse::initial_integrate(int /*vflag*/)
{
  vc[0] += dtf * acc[0];
  vc[1] += dtf * acc[1];
  omega += dtf * alpha;
  // as for the fluid (fix sph/tvf): a body particle that would move beyond
  // the kernel support in one step belongs to a run that has blown up; the
  // state is the same on every rank, so all of them stop here, with the
  // values, before the particles reach LAMMPS' binning (which would abort on
  // one rank without a message in the log). !(x <= 1) also catches inf/nan.
  const double speed = std::hypot(vc[0], vc[1]) + fabs(omega) * MAX(a, b);
  const double moves = dtv * speed / pair->kernel.cut;
  if (!(moves <= 1.0)) {
    if (!std::isfinite(xc[0] + xc[1] + theta + vc[0] + vc[1] + omega))
      error->all(FLERR,
                 "Fix rigid/ellipse {}: step {}: the body state is not finite (X {} Y {} theta {} "
                 "U {} V {} Omega {}; fluid force {} {}, torque {}): the run is unstable",
                 id, update->ntimestep, xc[0], xc[1], theta, vc[0], vc[1], omega, fsum[0],
                 fsum[1], tsum);
    error->all(FLERR,
               "Fix rigid/ellipse {}: step {}: the body would move {:.3g} kernel supports in one "
               "step (U {} V {} Omega {}; fluid force {} {}, torque {}): the run is unstable",
               id, update->ntimestep, moves, vc[0], vc[1], omega, fsum[0], fsum[1], tsum);
  }
  xc[0] += dtv * vc[0];
  xc[1] += dtv * vc[1];
  theta += dtv * omega;
  place_particles();
}

void FixRigidEllipse::post_force(int /*vflag*/)
{
  double **x = atom->x, **f = atom->f;
  int *mask = atom->mask;
  imageint *image = atom->image;
  // force, torque, contact pairs and the slip sums of the surface: one
  // reduction per step
  const double *ss = slipfix->local_slip_sums();
  double loc[6] = {0.0, 0.0, 0.0, (double) contact.pairs, ss[0], ss[1]}, tot[6];
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    double u[3];
    domain->unmap(x[i], image[i], u);
    loc[0] += f[i][0];
    loc[1] += f[i][1];
    loc[2] += (u[0] - xc[0]) * f[i][1] - (u[1] - xc[1]) * f[i][0] + pair->lever_torque(i);
  }
  MPI_Allreduce(loc, tot, 6, MPI_DOUBLE, MPI_SUM, world);
  wallsph_active = tot[3] > 0.0;
  const double ftm2v = force->ftm2v;
  fsum[0] = tot[0] * ftm2v;
  fsum[1] = tot[1] * ftm2v;
  tsum = tot[2] * ftm2v;
  // The viscous pair force eta (v_i - v_j) W'/r is a Laplacian form: the
  // momentum it carries through a surface is eta grad(u) . n, not the
  // traction eta (grad u + grad u^T) . n. The difference, eta (grad u)^T . n,
  // adds up to a torque eta * circulation of the fluid velocity on the
  // surface and no net force (for a rigid no-slip surface the circulation is
  // 2 A Omega: a spinning body would feel half its resistance). Remove it;
  // the circulation is the body's 2 A Omega plus that of the slip velocity.
  if (torque_correction) {
    const double gamma = 2.0 * M_PI * a * b * omega + perimeter * FixSPHSlip::mean_slip(tot + 4);
    tcorr = -eta_fluid * gamma;
    tsum += tcorr;
  }
  wall_repulsion();
  if (wallsph_on) {
    // a contact pair needs a body particle within the cutoff of a wall
    // particle: both lie inside their surfaces, so not before the gap is
    // below the cutoff; the skin covers the motion until the next step
    contact.near = gapmin < pair->cut_global + neighbor->skin;
  }
  const double *g = hub->gravity;
  acc[0] = (fsum[0] + fwall[0] + fext[0]) / mass + (bodyforce ? g[0] : 0.0);
  acc[1] = (fsum[1] + fwall[1] + fext[1]) / mass + (bodyforce ? g[1] : 0.0);
  alpha = (tsum + twall) / inertia;
}

void FixRigidEllipse::final_integrate()
{
  vc[0] += dtf * acc[0];
  vc[1] += dtf * acc[1];
  omega += dtf * alpha;
  // particle velocities at the full step (continuity, output)
  double **v = atom->v, **x = atom->x;
  int *mask = atom->mask;
  imageint *image = atom->image;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    double u[3];
    domain->unmap(x[i], image[i], u);
    v[i][0] = vc[0] - omega * (u[1] - xc[1]);
    v[i][1] = vc[1] + omega * (u[0] - xc[0]);
  }
}

/* ----------------------------------------------------------------------
   short-range repulsion (METHOD 4.2) at the ellipse point x_e closest to
   each plane wall: f = C_m/eps ((gap - dr)/dr)^2 n for gap < dr, and its
   torque about the centre
------------------------------------------------------------------------- */

void FixRigidEllipse::wall_repulsion()
{
  fwall[0] = fwall[1] = twall = 0.0;
  repulsion_active = 0;
  gapmin = INFINITY;
  const double c = cos(theta), s = sin(theta);
  // M = R diag(a^2, b^2) R^T
  const double m00 = a * a * c * c + b * b * s * s, m11 = a * a * s * s + b * b * c * c;
  const double m01 = (a * a - b * b) * c * s;
  for (int w = 0; w < (int) walls.size(); w++) {
    const double *p = walls[w].point, *n = walls[w].normal;
    const double mn0 = m00 * n[0] + m01 * n[1], mn1 = m01 * n[0] + m11 * n[1];
    const double len = sqrt(n[0] * mn0 + n[1] * mn1);
    const double ex = xc[0] - mn0 / len, ey = xc[1] - mn1 / len;    // closest point x_e
    const double gw = (ex - p[0]) * n[0] + (ey - p[1]) * n[1];
    if (w < 2) gap[w] = gw;
    gapmin = MIN(gapmin, gw);
    if (!repulsion_on || gw >= drep) continue;
    const double q = (gw - drep) / drep;
    const double fr = cm / eps * q * q;
    fwall[0] += fr * n[0];
    fwall[1] += fr * n[1];
    twall += (ex - xc[0]) * fr * n[1] - (ey - xc[1]) * fr * n[0];
    repulsion_active = 1;
  }
}

/* ----------------------------------------------------------------------
   health check (with fix sph/tvf's, same interval and action): the body
   overlapping a wall, and fluid atoms inside the ellipse. Either can
   happen with every value finite (doc/stability.rst, the pressed ellipse).
   The band is lattice particles inside a curved surface, so the discrete
   surface departs from the ellipse by up to half a spacing: only fluid
   deeper than that counts (measured: healthy runs reach 0.1 h, the
   pressed ellipse 0.64 h by step 800 and 3.4 h by step 2900)
------------------------------------------------------------------------- */

bigint FixRigidEllipse::fluid_inside(double &deepest)
{
  double **x = atom->x;
  int *mask = atom->mask;
  const int fluidbit = hub->groupbit;
  const double c = cos(theta), s = sin(theta);
  bigint count = 0, all;
  double dmax = 0.0;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & fluidbit)) continue;
    double d[2] = {x[i][0] - xc[0], x[i][1] - xc[1]};
    // nearest periodic image by hand: Domain::minimum_image() changed its
    // signature in newer LAMMPS
    for (int k = 0; k < 2; k++)
      if (domain->periodicity[k]) d[k] -= domain->prd[k] * std::round(d[k] / domain->prd[k]);
    const double px = c * d[0] + s * d[1], py = c * d[1] - s * d[0];    // body frame
    if ((px / a) * (px / a) + (py / b) * (py / b) >= 1.0) continue;
    double gx, gy;
    SPHEllipse::nearest_point(a, b, px, py, gx, gy);
    const double depth = sqrt((px - gx) * (px - gx) + (py - gy) * (py - gy));
    if (depth <= 0.5 * spacing) continue;
    count++;
    dmax = MAX(dmax, depth);
  }
  MPI_Allreduce(&count, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  MPI_Allreduce(&dmax, &deepest, 1, MPI_DOUBLE, MPI_MAX, world);
  return all;
}

void FixRigidEllipse::end_of_step()
{
  if (check_every <= 0) return;
  const double h = pair->kernel.h;
  std::vector<std::string> msgs;
  const double overlap = gapmin < 0.0 ? -gapmin : 0.0;
  if (hub->check_due(overlap, warned_overlap))
    msgs.push_back(fmt::format("Fix rigid/ellipse {}: step {}: the ellipse overlaps a wall by {:.3g} "
                               "({:.2g} h): the wall interaction did not keep it off (keywords "
                               "repulsion, wall/sph; see doc/stability)",
                               id, update->ntimestep, overlap, overlap / h));
  double deepest;
  const bigint inside = fluid_inside(deepest);
  if (hub->check_due((double) inside, warned_inside))
    msgs.push_back(fmt::format("Fix rigid/ellipse {}: step {}: {} fluid atom(s) more than half a "
                               "spacing inside the ellipse, the deepest {:.3g} ({:.2g} h): fluid "
                               "is crossing its surface (lower the time step, raise the sound "
                               "speed; see doc/stability)",
                               id, update->ntimestep, inside, deepest, deepest / h));
  hub->check_report(msgs);
}

/* ----------------------------------------------------------------------
   global vector: X Y theta U V Omega Fx Fy T gap1 gap2 repulsion wall/sph
------------------------------------------------------------------------- */

double FixRigidEllipse::compute_vector(int n)
{
  const double out[14] = {xc[0],
                          xc[1],
                          theta,
                          vc[0],
                          vc[1],
                          omega,
                          fsum[0] + fwall[0],
                          fsum[1] + fwall[1],
                          tsum + twall,
                          gap[0],
                          gap[1],
                          (double) repulsion_active,
                          (double) wallsph_active,
                          tcorr};
  return out[n];
}

/* ---------------------------------------------------------------------- */

void FixRigidEllipse::grow_arrays(int nmax)
{
  memory->grow(body, nmax, NBODY, "rigid/ellipse:body");
}

void FixRigidEllipse::copy_arrays(int i, int j, int)
{
  for (int k = 0; k < NBODY; k++) body[j][k] = body[i][k];
}

int FixRigidEllipse::pack_exchange(int i, double *buf)
{
  for (int k = 0; k < NBODY; k++) buf[k] = body[i][k];
  return NBODY;
}

int FixRigidEllipse::unpack_exchange(int nlocal, double *buf)
{
  for (int k = 0; k < NBODY; k++) body[nlocal][k] = buf[k];
  return NBODY;
}

int FixRigidEllipse::pack_restart(int i, double *buf)
{
  buf[0] = NBODY + 1;
  for (int k = 0; k < NBODY; k++) buf[k + 1] = body[i][k];
  return NBODY + 1;
}

void FixRigidEllipse::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  for (int k = 0; k < NBODY; k++) body[nlocal][k] = extra[nlocal][m++];
}

int FixRigidEllipse::size_restart(int)
{
  return NBODY + 1;
}

int FixRigidEllipse::maxsize_restart()
{
  return NBODY + 1;
}

void FixRigidEllipse::write_restart(FILE *fp)
{
  if (comm->me == 0) {
    // layout 2: a tag no centre coordinate has (layout 1 began with the
    // centre), the layout, the semi-axes (a command with other axes is
    // refused) and the body's atom count, then the state as in layout 1
    double list[14] = {RESTART_TAG, 2.0, a, b, (double) nbody, xc[0], xc[1], theta,
                       vc[0], vc[1], omega, acc[0], acc[1], alpha};
    int size = 14 * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), 14, fp);
  }
}

void FixRigidEllipse::restart(char *buf)
{
  auto list = (double *) buf;
  if (list[0] == RESTART_TAG) {
    if (list[1] != 2.0)
      error->all(FLERR, "Fix rigid/ellipse {}: restart layout {} is not known to this version", id,
                 list[1]);
    if (list[2] != a || list[3] != b)
      error->all(FLERR,
                 "Fix rigid/ellipse {}: the restart's body has semi-axes {} {}, the command {} {}: "
                 "its atoms were placed for the restart's",
                 id, list[2], list[3], a, b);
    nbody = static_cast<bigint>(list[4]);
    list += 5;
  }
  // a restarted body has moved from the command's start, so this is the
  // ordinary case: said in the log, not warned
  if (comm->me == 0 && (list[0] != cmd_state[0] || list[1] != cmd_state[1] || list[2] != cmd_state[2]))
    utils::logmesg(lmp,
                   "fix rigid/ellipse {}: continuing the restart's body at ({:.8g}, {:.8g}), "
                   "theta {:.8g} deg; the command's xc yc theta ({:.8g}, {:.8g}, {:.8g}) are not "
                   "used\n",
                   id, list[0], list[1], list[2] * 180.0 / M_PI, cmd_state[0], cmd_state[1],
                   cmd_state[2] * 180.0 / M_PI);
  xc[0] = list[0];
  xc[1] = list[1];
  theta = list[2];
  vc[0] = list[3];
  vc[1] = list[4];
  omega = list[5];
  acc[0] = list[6];
  acc[1] = list[7];
  alpha = list[8];
  body_set = 1;
  restored = 1;
}

double FixRigidEllipse::memory_usage()
{
  return (double) atom->nmax * NBODY * sizeof(double);
}
