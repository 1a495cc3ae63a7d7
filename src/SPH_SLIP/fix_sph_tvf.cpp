/* ----------------------------------------------------------------------
   SPH_SLIP package for LAMMPS: fix sph/tvf
   See doc/fix_sph_tvf.rst and METHOD section 2.
------------------------------------------------------------------------- */

#include "fix_sph_tvf.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_sph_slip.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair_sph_tvf.h"
#include "sph_slip_compat.h"
#include "sph_slip_parse.h"
#include "update.h"

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr int NKICK = 7;
static constexpr int NRESTART = 3 + NKICK;
enum { CHECK_WARN = 0, CHECK_ERROR = 1 };    // CHECK_ERROR: see check_stops()
// default time-step coefficients: twice METHOD.md's limits 0.25 and 0.125, as
// issue 12 asked. Margins: acoustic >= 3.2 on the flagship family at b/dx 5;
// viscous 1.3-1.4 (the flagship at Re 1 runs 0.325 at b/dx 10, 0.35 at b/dx
// 5, stops at 0.455), 1.6 for a body pressed onto a wall at the scene's sound
// speed (doc/integration.rst, "The default step"); dt/auto 0.5 gives
// METHOD.md's step exactly
static constexpr double DT_ACOUSTIC = 0.5;
static constexpr double DT_VISCOUS = 0.25;
// the reference step: METHOD.md's acoustic and viscous limits, so that a
// run above METHOD.md's own step regularises as that step does
static constexpr double DTREF_ACOUSTIC = 0.25;
static constexpr double DTREF_VISCOUS = 0.125;

/* ----------------------------------------------------------------------
   fix ID fluid sph/tvf [reset N] [bodyforce gx gy gz] [transport yes|no]
                        [dt/auto fraction] [check N limit warn|error | check no]
                        [density kicked|staged] [dt/acoustic C]
                        [dt/reference C|none] [dt/reference/viscous C|none]
                        [dt/viscous C]
------------------------------------------------------------------------- */

FixSPHTVF::FixSPHTVF(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), vaux(nullptr), transport(1), reset_steps(10), reset_every(10),
    staged(1), pair(nullptr), kick(nullptr), dtv(0.0), dtf(0.0), dtb(0.0), dtref(0.0),
    dt_reference(DTREF_ACOUSTIC), dt_reference_visc(DTREF_VISCOUS), dtref_viscous(0), visc_reference_given(0), dt_factor(0.0), dt_acoustic(DT_ACOUSTIC), dt_viscous(DT_VISCOUS), restored(0),
    keep_boundary_rho(0), vaux_valid(0), check_every(100), check_limit(0.03), check_action(CHECK_WARN), warned_rho(0.0),
    run_dev_max(0.0), run_dev_warned(0.0), run_dev_step(-1), run_dev_stats{0.0, 0, 0}, warned_cross(0.0)
{
  if (!atom->rho_flag)
    error->all(FLERR, "Fix sph/tvf requires atom_style sph");
  gravity[0] = gravity[1] = gravity[2] = 0.0;
  dt_limits[0] = dt_limits[1] = dt_limits[2] = 0.0;

  int iarg = 3;
  while (iarg < narg) {
    const char *key = arg[iarg];
    auto need = [&](int n) {
      if (iarg + n >= narg)
        error->all(FLERR, "Illegal fix sph/tvf command: keyword {} needs {} value(s)", key, n);
    };
    if (strcmp(key, "reset") == 0) {
      need(1);
      reset_steps = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (reset_steps < 0)
        error->all(FLERR, "Fix sph/tvf: reset interval {} must be >= 0 (0 = never)", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(key, "dt/viscous") == 0) {
      need(1);
      dt_viscous = SPHSlipParse::finite(FLERR, "Fix sph/tvf", arg[iarg + 1], lmp);
      if (!(dt_viscous > 0.0))
        error->all(FLERR, "Fix sph/tvf: dt/viscous coefficient {} must be > 0", arg[iarg + 1]);
      if (dt_viscous > 0.5 && comm->me == 0)
        error->warning(FLERR, "Fix sph/tvf: dt/viscous {} is above 0.5, the largest coefficient "
                       "measured stable (Taylor-Green at Re 1 blows up at 0.7; doc/integration)",
                       arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(key, "dt/reference") == 0 || strcmp(key, "dt/reference/viscous") == 0) {
      // a coefficient > 0, or none (0: that reference off)
      need(1);
      double c = 0.0;
      if (strcmp(arg[iarg + 1], "none") != 0) {
        c = SPHSlipParse::finite(FLERR, "Fix sph/tvf", arg[iarg + 1], lmp);
        if (!(c > 0.0))
          error->all(FLERR, "Fix sph/tvf: {} {} must be none or a coefficient > 0", key,
                     arg[iarg + 1]);
      }
      if (strcmp(key, "dt/reference") == 0) dt_reference = c;
      else dt_reference_visc = c, visc_reference_given = 1;
      iarg += 2;
    } else if (strcmp(key, "bodyforce") == 0) {
      need(3);
      for (int k = 0; k < 3; k++) gravity[k] = SPHSlipParse::finite(FLERR, "Fix sph/tvf", arg[iarg + 1 + k], lmp);
      iarg += 4;
    } else if (strcmp(key, "transport") == 0) {
      need(1);
      transport = SPHSlipCompat::yes_no(arg[iarg + 1]);
      if (transport < 0)
        error->all(FLERR, "Fix sph/tvf: transport must be yes or no, not {}", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(key, "dt/auto") == 0) {
      need(1);
      dt_factor = SPHSlipParse::finite(FLERR, "Fix sph/tvf", arg[iarg + 1], lmp);
      if (dt_factor <= 0.0)
        error->all(FLERR, "Fix sph/tvf: dt/auto fraction {} must be > 0", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(key, "dt/acoustic") == 0) {
      need(1);
      dt_acoustic = SPHSlipParse::finite(FLERR, "Fix sph/tvf", arg[iarg + 1], lmp);
      if (!(dt_acoustic > 0.0))
        error->all(FLERR, "Fix sph/tvf: dt/acoustic coefficient {} must be finite and > 0",
                   arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(key, "check") == 0) {
      need(1);
      if (strcmp(arg[iarg + 1], "no") == 0) {
        check_every = 0;
        iarg += 2;
      } else {
        need(3);
        check_every = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
        if (check_every <= 0)
          error->all(FLERR, "Fix sph/tvf: check interval {} must be > 0 (or: check no)", arg[iarg + 1]);
        check_limit = SPHSlipParse::finite(FLERR, "Fix sph/tvf", arg[iarg + 2], lmp);
        if (check_limit <= 0.0)
          error->all(FLERR, "Fix sph/tvf: check density limit {} must be > 0", arg[iarg + 2]);
        if (strcmp(arg[iarg + 3], "warn") == 0) check_action = CHECK_WARN;
        else if (strcmp(arg[iarg + 3], "error") == 0) check_action = CHECK_ERROR;
        else
          error->all(FLERR, "Fix sph/tvf: check action must be warn or error, not {}", arg[iarg + 3]);
        iarg += 4;
      }
    } else if (strcmp(key, "density") == 0) {
      need(1);
      if (strcmp(arg[iarg + 1], "kicked") == 0) staged = 0;
      else if (strcmp(arg[iarg + 1], "staged") == 0) staged = 1;
      else error->all(FLERR, "Fix sph/tvf: density {} must be kicked or staged", arg[iarg + 1]);
      iarg += 2;
    } else
      error->all(FLERR, "Illegal fix sph/tvf command: unknown keyword {}", key);
  }
  if (domain->dimension == 2 && gravity[2] != 0.0)
    error->all(FLERR, "Fix sph/tvf: bodyforce z component must be 0 in 2d");

  if (dt_reference <= 0.0 && visc_reference_given && comm->me == 0)
    error->warning(FLERR, "Fix sph/tvf {}: dt/reference none switches the reference step off; "
                   "dt/reference/viscous is ignored", id);

  time_integrate = 1;
  restart_global = 1;
  restart_peratom = 1;
  // rho and the auxiliary velocity; its z component only in 3D (issue 14)
  comm_forward = domain->dimension == 3 ? 4 : 3;
  comm_reverse = 0;    // init(): the boundary sums of ghost atoms
  bsum = nullptr;
  bsum_nmax = 0;
  boundary_bits = 0;
  if (check_every > 0) nevery = check_every;
  vector_flag = 1;
  size_vector = 10;
  global_freq = 1;
  extvector = 0;
  maxexchange = 3 + NKICK;

  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) set_arrays(i);
}

FixSPHTVF::~FixSPHTVF()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(vaux);
  memory->destroy(kick);
  memory->destroy(bsum);
}

FixSPHTVF *FixSPHTVF::find(LAMMPS *lmp, const std::string &who)
{
  FixSPHTVF *hub = nullptr;
  int nfound = 0;
  for (int i = 0; i < lmp->modify->nfix; i++)
    if (strcmp(lmp->modify->fix[i]->style, "sph/tvf") == 0) {
      hub = dynamic_cast<FixSPHTVF *>(lmp->modify->fix[i]);
      nfound++;
    }
  if (nfound == 0) lmp->error->all(FLERR, "{} requires fix sph/tvf (the fluid integrator)", who);
  if (nfound > 1) lmp->error->all(FLERR, "{} allows only one fix sph/tvf ({} defined)", who, nfound);
  return hub;
}

bool FixSPHTVF::groups_share_atoms(LAMMPS *lmp, int bits_a, int bits_b)
{
  int both = 0, any;
  const int *mask = lmp->atom->mask;
  for (int i = 0; i < lmp->atom->nlocal && !both; i++)
    if ((mask[i] & bits_a) && (mask[i] & bits_b)) both = 1;
  MPI_Allreduce(&both, &any, 1, MPI_INT, MPI_MAX, lmp->world);
  return any != 0;
}

int FixSPHTVF::setmask()
{
  // POST_NEIGHBOR: the boundary-fluid pairs of the new list (boundary_sums)
  return INITIAL_INTEGRATE | PRE_FORCE | FINAL_INTEGRATE | POST_NEIGHBOR | MIN_POST_NEIGHBOR |
      (check_every > 0 ? END_OF_STEP : 0);
}

void FixSPHTVF::post_neighbor()
{
  if (pair) pair->list_rebuilt();
}

/* ---------------------------------------------------------------------- */

void FixSPHTVF::init()
{
  pair = dynamic_cast<PairSPHTVF *>(force->pair_match("^sph/tvf", 0));
  if (!pair) error->all(FLERR, "Fix sph/tvf requires pair_style sph/tvf");
  prunes_at_setup = pair->prune_count;    // a minimisation has no setup() (post_run's count)
  // the fix integrates with the pair's forces, density rates and background
  // force of this step: a skipped pair computation would reuse stale ones
  if (!pair->compute_flag)
    error->all(FLERR, "Fix sph/tvf {}: pair_modify compute no leaves it without forces", id);
  pair->staged = staged;
  if (atom->rmass_flag) error->all(FLERR, "Fix sph/tvf requires per-type masses");
  if (group->count(igroup) == 0)
    error->all(FLERR, "Fix sph/tvf {}: group {} has no atoms: nothing to integrate", id,
               group->names[igroup]);
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "Fix sph/tvf {} does not support run_style {}: use run_style verlet", id,
               update->integrate_style);
  if (!(update->dt > 0.0) && dt_factor <= 0.0)
    error->all(FLERR, "Fix sph/tvf {}: timestep {} must be > 0 (or let dt/auto choose it)", id,
               update->dt);

  collect_boundaries();
  // the boundary sums of ghost atoms (newton on): only with boundary fixes
  // (init() comes before comm->init(), which sizes the buffers)
  comm_reverse = boundaries.empty() ? 0 : BS_N;

  if (dt_factor > 0.0) {
    const double dt = auto_timestep();
    if (dt != update->dt) {
      update->dt = dt;
      update->dt_default = 0;
      for (int i = 0; i < modify->nfix; i++) modify->fix[i]->reset_dt();
      if (comm->me == 0)
        utils::logmesg(lmp,
                       "fix sph/tvf: timestep {:.6g} = {} x min(acoustic {:.6g}, viscous {:.6g}, "
                       "body force {:.6g})\n",
                       dt, dt_factor, dt_limits[0], dt_limits[1], dt_limits[2]);
    }
  }
  // the smaller of the acoustic and the viscous reference (dt/reference
  // none switches both off): where the viscous limit binds (Re 1, the
  // study's b/dx 20) METHOD.md's step is the viscous one
  {
    const double h = pair->kernel.h;
    const double nu = pair->max_viscosity() / pair->eos.rho0;
    dtref = dt_reference * h / pair->eos.c;
    dtref_viscous = 0;
    if (dt_reference > 0.0 && dt_reference_visc > 0.0 && nu > 0.0 &&
        dt_reference_visc * h * h / nu < dtref) {
      dtref = dt_reference_visc * h * h / nu;
      dtref_viscous = 1;
    }
  }
  reset_dt();
  if (comm->me == 0 && dtb != dtf) {
    const std::string shift =
        transport ? fmt::format("transport shift over {:.6g}, ", 2.0 * dtb) : std::string();
    const std::string summ = reset_steps > 0
        ? fmt::format("density summation every {} steps", reset_every)
        : std::string("no density summation (reset 0)");
    utils::logmesg(lmp, "fix sph/tvf: timestep {:.6g} > dt/reference{} {:.6g}: {}{}\n", dtv,
                   dtref_viscous ? "/viscous" : "", 2.0 * dtb, shift, summ);
  }
}

/* ----------------------------------------------------------------------
   the three limits of METHOD section 2 with the kernel's h
------------------------------------------------------------------------- */

double FixSPHTVF::auto_timestep()
{
  const double h = pair->kernel.h;
  const double nu = pair->max_viscosity() / pair->eos.rho0;
  const double g = sqrt(gravity[0] * gravity[0] + gravity[1] * gravity[1] + gravity[2] * gravity[2]);
  dt_limits[0] = dt_acoustic * h / pair->eos.c;
  dt_limits[1] = nu > 0.0 ? dt_viscous * h * h / nu : INFINITY;
  dt_limits[2] = g > 0.0 ? 0.25 * sqrt(h / g) : INFINITY;
  return dt_factor * MIN(dt_limits[0], MIN(dt_limits[1], dt_limits[2]));
}

void FixSPHTVF::reset_dt()
{
  dtv = update->dt;
  dtf = 0.5 * update->dt;
  // METHOD.md's shift v~ - v = dt/2 a_b and its reset every N steps both
  // scale with the step, not with time: above the reference step
  // dt_ref = min(C_ref h/c, C_refv h^2/nu) (METHOD's step by default) they are those of
  // a step dt_ref, so that a larger step gives the same regularisation per
  // unit time (doc/integration.rst); at or below it, METHOD's exactly
  // (dtref is set in init(): newer LAMMPS' timestep command calls this
  // between runs, when the pair style may have been replaced)
  dtb = dtf;
  reset_every = reset_steps;
  if (dt_reference > 0.0 && dtref > 0.0) {
    if (dtv > dtref * (1.0 + 1e-12)) {
      dtb = 0.5 * dtref;
      const double steps = reset_steps * dtref / dtv;
      if (reset_steps > 0) reset_every = steps < 1.5 ? 1 : static_cast<int>(std::lround(steps));
    }
  }
}

/* ---------------------------------------------------------------------- */

void FixSPHTVF::setup_pre_force(int /*vflag*/)
{
  // 'run N pre no' skips init(): the boundary fixes of now, each set up
  // against this fix by an init() (a fix sph/slip defined since needs one)
  collect_boundaries();
  for (auto b : boundaries)
    if (b->hub_fix() != this)
      error->all(FLERR, "Fix sph/slip {} was defined after the last setup: run it with 'pre yes'",
                 b->id);
  double **v = atom->v;
  double *rho = atom->rho;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  int bad = 0;
  for (int i = 0; i < nlocal; i++) {
    if (!(rho[i] > 0.0)) bad = 1;
    if (!vaux_valid && (mask[i] & groupbit))
      for (int k = 0; k < 3; k++) vaux[i][k] = v[i][k];
  }
  int anybad;
  MPI_Allreduce(&bad, &anybad, 1, MPI_INT, MPI_MAX, world);
  if (anybad)
    error->all(FLERR, "Fix sph/tvf: an atom has density <= 0 or NaN; set it with 'set ... sph/rho'");
  vaux_valid = 1;
  // staged: the next continuity pass reads the boundary densities of the last
  // step's boundary update; the setup one below (at the current state, with
  // the body's current accelerations) would differ from them, so a restarted
  // run keeps them: saved here, put back in setup() after the setup force.
  // Atoms are not reordered in between (exchange, sort and borders come
  // before). ('run N pre no' does no init() and no setup in LAMMPS 29 Sep 2021.)
  keep_boundary_rho = staged && restored;
  boundary_rho.clear();
  if (keep_boundary_rho) boundary_rho.assign(rho, rho + nlocal);
  update_boundaries();
  comm_ghosts();
}

void FixSPHTVF::setup(int /*vflag*/)
{
  prunes_at_setup = pair->prune_count;
  run_dev_max = run_dev_warned = 0.0;
  run_dev_step = -1;
  if (keep_boundary_rho) {
    double *rho = atom->rho;
    int *mask = atom->mask;
    const int nlocal = atom->nlocal;
    if ((size_t) nlocal != boundary_rho.size())
      error->one(FLERR, "Fix sph/tvf: atoms changed between the setup stages ({} -> {})",
                 boundary_rho.size(), nlocal);
    for (int i = 0; i < nlocal; i++)
      if (!(mask[i] & groupbit)) rho[i] = boundary_rho[i];
    comm_ghosts();
    keep_boundary_rho = 0;
  }
  // a restart carries the accelerations of its last step: keep them so that
  // the continued run is the uninterrupted one
  if (!restored) save_kick();
  restored = 0;
}

/* ----------------------------------------------------------------------
   first half kick, transport velocity, drift, half density step
------------------------------------------------------------------------- */

void FixSPHTVF::initial_integrate(int /*vflag*/)
{
  double **x = atom->x, **v = atom->v;
  double *rho = atom->rho;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double gx = gravity[0], gy = gravity[1], gz = gravity[2];
  // a drift beyond the kernel support in one step (Mach > 12 at the
  // acoustic limit) is a run that has blown up: stop it here, before the
  // particle crosses walls or leaves the box (LAMMPS' lost-atoms error, or a
  // crash in its binning); the velocities may still be finite
  const double maxdrift = pair->kernel.cut;
  const double maxdrift2 = maxdrift * maxdrift;
  // a timestep command before 'run N pre no' (no init(), and the 2021
  // timestep command does not call reset_dt()) must not leave the old step
  if (dtv != update->dt) reset_dt();

  // the per-atom arrays by their contiguous storage (see store_kick)
  double *x0 = nlocal ? x[0] : nullptr, *v0 = nlocal ? v[0] : nullptr;
  double *u0 = nlocal ? vaux[0] : nullptr;
  const double *k0 = nlocal ? kick[0] : nullptr;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double *k = k0 + NKICK * (bigint) i;
    double *xi = x0 + 3 * (bigint) i, *vi = v0 + 3 * (bigint) i, *ui = u0 + 3 * (bigint) i;
    vi[0] += dtf * (k[0] + gx);
    vi[1] += dtf * (k[1] + gy);
    vi[2] += dtf * (k[2] + gz);
    if (transport) {
      ui[0] = vi[0] + dtb * k[4];
      ui[1] = vi[1] + dtb * k[5];
      ui[2] = vi[2] + dtb * k[6];
    } else {
      ui[0] = vi[0];
      ui[1] = vi[1];
      ui[2] = vi[2];
    }
    const double drift2 = dtv * dtv * (ui[0] * ui[0] + ui[1] * ui[1] + ui[2] * ui[2]);
    if (!(drift2 < maxdrift2)) unstable(i, sqrt(drift2) / maxdrift);
    xi[0] += dtv * ui[0];
    xi[1] += dtv * ui[1];
    xi[2] += dtv * ui[2];
    if (!staged) rho[i] += dtf * k[3];
  }
}

/* ----------------------------------------------------------------------
   before the force: density reset, boundary particles, ghost update
------------------------------------------------------------------------- */

void FixSPHTVF::pre_force(int /*vflag*/)
{
  // summed densities must reach the ghosts before the boundary fixes read
  // their fluid neighbours (else owned and ghost neighbours disagree)
  if (reset_every > 0 && update->ntimestep % reset_every == 0) {
    pair->density_summation();
    if (!boundaries.empty()) comm_ghosts();
  } else if (staged) {
    // rho^{n+1} = rho^n + dt drho/dt(x^{n+1}, v^{n+1/2}, rho^n): ghost x and
    // v are this step's (LAMMPS' forward communication after the drift),
    // ghost rho still rho^n (doc/integration.rst)
    pair->continuity();
    double *rho = atom->rho, *drho = atom->drho;
    int *mask = atom->mask;
    const int nlocal = atom->nlocal;
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & groupbit) rho[i] += dtv * drho[i];
    if (!boundaries.empty()) comm_ghosts();
  }
  update_boundaries();
  comm_ghosts();
}

// the fix sph/slip instances of the input (init(), and setup_pre_force(),
// since 'run N pre no' skips init(): an unfix in between would leave a
// pointer to a deleted fix)
void FixSPHTVF::collect_boundaries()
{
  boundaries.clear();
  for (int i = 0; i < modify->nfix; i++)
    if (strcmp(modify->fix[i]->style, "sph/slip") == 0)
      boundaries.push_back(dynamic_cast<FixSPHSlip *>(modify->fix[i]));
  boundary_bits = 0;
  for (auto b : boundaries) boundary_bits |= b->groupbit;
  if (pair) pair->list_rebuilt();    // groups may have changed between runs
}

void FixSPHTVF::update_boundaries()
{
  // boundary atoms without a boundary fix keep their own velocity in the
  // viscous force (a resting or prescribed-velocity wall)
  double **v = atom->v;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++)
    if (!(mask[i] & groupbit)) vaux[i][0] = v[i][0], vaux[i][1] = v[i][1], vaux[i][2] = v[i][2];
  if (boundaries.empty()) return;
  boundary_sums();
  for (auto b : boundaries) b->update_boundary();
}

/* ----------------------------------------------------------------------
   bsum of every boundary atom of a fix sph/slip: one pass over the pair
   style's half list (each pair once), so that no full neighbour list is
   needed. With newton on a pair of an owned and a ghost atom is listed on
   one rank only: the ghosts' sums go to their owners (reverse
   communication); with newton off it is listed on both, and each rank adds
   to its owned atoms only.
------------------------------------------------------------------------- */

void FixSPHTVF::boundary_sums()
{
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  if (atom->nmax > bsum_nmax) {
    bsum_nmax = atom->nmax;
    memory->destroy(bsum);
    memory->create(bsum, bsum_nmax, BS_N, "sph/tvf:bsum");
  }
  double **x = atom->x, **v = atom->v;
  const double *rho = atom->rho;
  const int *mask = atom->mask;
  const int bbits = boundary_bits, fbit = groupbit;
  for (int i = 0; i < nall; i++)
    if (mask[i] & bbits)
      for (int k = 0; k < BS_N; k++) bsum[i][k] = 0.0;

  const SPHKernel::Kernel &kernel = pair->kernel;
  const SPHSlip::EOS &eos = pair->eos;
  const double cutsq = kernel.cut * kernel.cut;
  const int newton = force->newton_pair;
  // boundary atom b, fluid neighbour f, d = x_b - x_f
  auto add = [&](int b, int f, const double *d, double w) {
    double *s = bsum[b];
    s[BS_W] += w;
    s[BS_P] += eos.pressure(rho[f]) * w;
    for (int k = 0; k < 3; k++) {
      s[BS_D + k] += d[k] * w;
      s[BS_V + k] += v[f][k] * w;
      s[BS_R + k] += rho[f] * d[k] * w;
    }
  };
  // the pair style's boundary-fluid pairs (collected when its list changes)
  const std::vector<int> &bpairs = pair->boundary_pairs(bbits);
  const int np = (int) bpairs.size() / 2;
  const int *bp = bpairs.data();
  for (int k = 0; k < np; k++) {
    const int b = bp[2 * k], f = bp[2 * k + 1];
    const double d[3] = {x[b][0] - x[f][0], x[b][1] - x[f][1], x[b][2] - x[f][2]};
    const double rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if (rsq < cutsq) add(b, f, d, kernel.W(sqrt(rsq)));
  }
  if (newton) SPHSlipCompat::reverse_comm(comm, this);
}

int FixSPHTVF::pack_reverse_comm(int n, int first, double *buf)
{
  const int *mask = atom->mask;
  int m = 0;
  for (int i = first; i < first + n; i++)
    for (int k = 0; k < BS_N; k++) buf[m++] = (mask[i] & boundary_bits) ? bsum[i][k] : 0.0;
  return m;
}

void FixSPHTVF::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int i = 0; i < n; i++) {
    double *s = bsum[list[i]];
    for (int k = 0; k < BS_N; k++) s[k] += buf[m++];
  }
}

void FixSPHTVF::comm_ghosts()
{
  SPHSlipCompat::forward_comm(comm, this);
}

/* ----------------------------------------------------------------------
   second half kick with the new accelerations
------------------------------------------------------------------------- */

// accelerations of atom i after the force: f/m, drho/dt, background
// (the per-atom arrays by their contiguous storage, LAMMPS' memory->grow
// layout: kick NKICK doubles per atom, f and fb 3; no pointer row to load)
static inline const double *store_kick(double *kick, int i, const double *f, const double *fb,
                                       const double *drho, double rm)
{
  double *k = kick + NKICK * (bigint) i;
  const double *fi = f + 3 * (bigint) i, *bi = fb + 3 * (bigint) i;
  k[0] = fi[0] * rm;
  k[1] = fi[1] * rm;
  k[2] = fi[2] * rm;
  k[3] = drho[i];
  k[4] = bi[0] * rm;
  k[5] = bi[1] * rm;
  k[6] = bi[2] * rm;
  return k;
}

void FixSPHTVF::final_integrate()
{
  // store this step's accelerations (next first half kick, restart) and
  // apply the second half kick in one pass
  double *v = atom->v[0];
  const double *f = atom->f[0], *fb = pair->bgforce[0];
  double *rho = atom->rho, *drho = atom->drho, *mass = atom->mass;
  int *type = atom->type, *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double ftm2v = force->ftm2v;
  const double gx = gravity[0], gy = gravity[1], gz = gravity[2];
  double *kick0 = nlocal ? kick[0] : nullptr;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double *k = store_kick(kick0, i, f, fb, drho, ftm2v / mass[type[i]]);
    double *vi = v + 3 * (bigint) i;
    vi[0] += dtf * (k[0] + gx);
    vi[1] += dtf * (k[1] + gy);
    vi[2] += dtf * (k[2] + gz);
    if (!staged) rho[i] += dtf * k[3];
    // an unstable run stops here with a message, before a NaN position
    // reaches LAMMPS' binning (which can corrupt memory)
    if (!std::isfinite(vi[0] + vi[1] + vi[2] + rho[i])) unstable(i);
  }
}

// one rank found it: print and flush before the abort (lmp's abort path
// loses buffered output)
void FixSPHTVF::unstable(int i, double drift)
{
  const std::string what =
      drift > 0.0 && std::isfinite(drift)
          ? fmt::format("would drift {:.3g} kernel supports in one step", drift)
          : std::string("has a non-finite velocity or density");
  const std::string msg = fmt::format(
      "Fix sph/tvf: atom {} {} at step {}: the run is unstable (time step, sound speed, body "
      "force or boundary guard)",
      atom->tag[i], what, update->ntimestep);
  if (screen) fprintf(screen, "ERROR on proc %d: %s\n", comm->me, msg.c_str()), fflush(screen);
  if (logfile) fprintf(logfile, "ERROR on proc %d: %s\n", comm->me, msg.c_str()), fflush(logfile);
  error->one(FLERR, msg);
}

void FixSPHTVF::save_kick()
{
  const double *f = atom->f[0], *fb = pair->bgforce[0];
  double *drho = atom->drho, *mass = atom->mass;
  int *type = atom->type, *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double ftm2v = force->ftm2v;
  double *kick0 = nlocal ? kick[0] : nullptr;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    store_kick(kick0, i, f, fb, drho, ftm2v / mass[type[i]]);
  }
}

/* ----------------------------------------------------------------------
   health check every check_every steps. A weakly compressible run can go
   wrong with every value finite: the density leaves the few-percent range
   the equation of state is meant for, or fluid creeps through a wall. The
   run then ends normally (doc/stability.rst, "silent failures"); this
   check names it in the log, or stops the run (action error).
------------------------------------------------------------------------- */

double FixSPHTVF::density_deviation(double *where, DensityStats *stats)
{
  double **x = atom->x;
  double *rho = atom->rho;
  int *mask = atom->mask;
  const double rho0 = pair ? pair->eos.rho0 : 1.0;    // output may come before init()
  struct {
    double value;
    int rank;
  } in = {0.0, comm->me}, out;
  double xw[3] = {0.0, 0.0, 0.0};
  double sums[3] = {0.0, 0.0, 0.0};    // sum dev^2, atoms above the limit, fluid atoms
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double dev = fabs(rho[i] / rho0 - 1.0);
    sums[0] += dev * dev;
    if (dev > check_limit) sums[1] += 1.0;
    sums[2] += 1.0;
    if (dev > in.value) {
      in.value = dev;
      for (int k = 0; k < 3; k++) xw[k] = x[i][k];
    }
  }
  MPI_Allreduce(&in, &out, 1, MPI_DOUBLE_INT, MPI_MAXLOC, world);
  if (where) {
    MPI_Bcast(xw, 3, MPI_DOUBLE, out.rank, world);
    for (int k = 0; k < 3; k++) where[k] = xw[k];
  }
  if (stats) {
    double all[3];
    MPI_Allreduce(sums, all, 3, MPI_DOUBLE, MPI_SUM, world);
    stats->rms = all[2] > 0.0 ? sqrt(all[0] / all[2]) : 0.0;
    stats->above = (bigint) all[1];
    stats->nfluid = (bigint) all[2];
  }
  return out.value;
}

// the field behind a density warning, for the log
std::string FixSPHTVF::density_field(const DensityStats &s) const
{
  return fmt::format("{} of {} fluid atoms above it, rms {:.3g}%", s.above, s.nfluid, 100.0 * s.rms);
}

// fluid atoms on the solid side of a plane wall (fix sph/slip plane); the
// deepest of them and the ID of its wall (all ranks)
bigint FixSPHTVF::wall_crossings(double &deepest, std::string &wall)
{
  double **x = atom->x;
  int *mask = atom->mask;
  bigint total = 0;
  deepest = 0.0;
  for (auto b : boundaries) {
    double p[3], n[3];
    if (!b->plane(p, n)) continue;
    bigint count = 0, all;
    double dmax = 0.0, gmax;
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      const double depth = (p[0] - x[i][0]) * n[0] + (p[1] - x[i][1]) * n[1] + (p[2] - x[i][2]) * n[2];
      if (depth > 0.0) {
        count++;
        dmax = MAX(dmax, depth);
      }
    }
    MPI_Allreduce(&count, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
    MPI_Allreduce(&dmax, &gmax, 1, MPI_DOUBLE, MPI_MAX, world);
    total += all;
    if (all > 0 && gmax >= deepest) {
      deepest = gmax;
      wall = b->id;
    }
  }
  return total;
}

void FixSPHTVF::end_of_step()
{
  double where[3], deepest;
  std::string wall;
  DensityStats field;
  const double dev = density_deviation(where, &field);
  const bigint ncross = wall_crossings(deepest, wall);
  const double h = pair->kernel.h;
  std::vector<std::string> msgs;
  if (dev > run_dev_max) {
    run_dev_max = dev;
    run_dev_step = update->ntimestep;
    run_dev_stats = field;
    for (int k = 0; k < 3; k++) run_dev_where[k] = where[k];
  }
  if (dev > check_limit && check_due(dev, warned_rho)) {
    run_dev_warned = MAX(run_dev_warned, dev);
    msgs.push_back(fmt::format(
        "Fix sph/tvf {}: step {}: the fluid density deviates {:.4g}% from rho0 at ({:.4g}, "
        "{:.4g}, {:.4g}), above the check limit of {:.3g}% ({}): an rms near the limit or many "
        "atoms above it mean the flow is no longer weakly compressible, a few atoms far above "
        "the rms particle disorder (raise the sound speed or lower the time step; see "
        "doc/stability)",
        id, update->ntimestep, 100.0 * dev, where[0], where[1], where[2], 100.0 * check_limit,
        density_field(field)));
  }
  if (check_due((double) ncross, warned_cross))
    msgs.push_back(fmt::format(
        "Fix sph/tvf {}: step {}: {} fluid atom(s) beyond the plane of wall fix sph/slip {}, the "
        "deepest {:.3g} ({:.2g} h) inside: fluid is crossing the wall (lower the time step, raise "
        "the sound speed, keep the d_E guard on; see doc/stability)",
        id, update->ntimestep, ncross, wall, deepest, deepest / h));
  for (auto b : boundaries) {
    const bigint nb = b->take_bounded();
    if (check_due((double) nb, b->warned_bounded))
      msgs.push_back(fmt::format(
          "Fix sph/tvf {}: step {}: {} boundary density value(s) of fix sph/slip {} raised to "
          "{:.3g} rho0 since the last check: the extrapolated pressure falls below chi - "
          "{:.3g} rho0 c^2 (body force or body acceleration away from the fluid; see "
          "doc/fix_sph_slip)",
          id, update->ntimestep, nb, b->id, FixSPHSlip::RHO_FLOOR, 1.0 - FixSPHSlip::RHO_FLOOR));
  }
  check_report(msgs);
}

// the largest deviation of the run's checks when no warning showed it (a
// second peak below twice the first warning is otherwise never reported)
void FixSPHTVF::post_run()
{
  // how often the pair style pruned its list (to choose the neighbor skin)
  if (pair && pair->prune_skin > 0.0 && update->nsteps > 0) {
    bigint mine = pair->prune_count - prunes_at_setup, most = 0;
    MPI_Allreduce(&mine, &most, 1, MPI_LMP_BIGINT, MPI_MAX, world);
    if (comm->me == 0)
      utils::logmesg(lmp, "Pair sph/tvf: {} prunings of the neighbour list in this run (the most of one rank; "
                     "cutoff + {:.6g}, neighbor skin {:.6g})\n", most, pair->prune_skin, neighbor->skin);
  }
  // 'run N pre no' continues this run without setup(), which resets these:
  // its count starts here, and its end reports a peak above every one
  // reported so far (before, each such segment counted the earlier prunings
  // again and repeated this run's density peak)
  if (pair) prunes_at_setup = pair->prune_count;
  const double dev_max = run_dev_max, dev_warned = run_dev_warned;
  run_dev_max = 0.0;
  run_dev_warned = MAX(dev_warned, dev_max);
  if (check_every <= 0 || !(dev_max > check_limit) || !(dev_max > dev_warned)) return;
  if (comm->me == 0)
    error->warning(FLERR,
                   "Fix sph/tvf {}: step {}: the fluid density deviates {:.4g}% from rho0 at ({:.4g}, "
                   "{:.4g}, {:.4g}), above the check limit of {:.3g}% ({}): the largest deviation "
                   "of this run's checks, not reported before (a warning repeats only when its "
                   "value has doubled; see doc/fix_sph_tvf)",
                   id, run_dev_step, 100.0 * dev_max, run_dev_where[0], run_dev_where[1],
                   run_dev_where[2], 100.0 * check_limit, density_field(run_dev_stats));
}

void FixSPHTVF::check_report(const std::vector<std::string> &findings)
{
  if (findings.empty()) return;
  if (check_stops()) error->all(FLERR, findings.front());
  if (comm->me == 0)
    for (const auto &m : findings) error->warning(FLERR, m);
}

/* ----------------------------------------------------------------------
   global vector: dt, max |rho/rho0 - 1| over fluid, fluid kinetic energy,
   fluid momentum (3), number of fluid atoms, fluid atoms beyond wall planes,
   rms |rho/rho0 - 1| over fluid, fluid atoms above the check limit
------------------------------------------------------------------------- */

double FixSPHTVF::compute_vector(int n)
{
  if (n == 0) return update->dt;
  if (n == 1) return density_deviation(nullptr);
  if (n == 8 || n == 9) {
    DensityStats field;
    density_deviation(nullptr, &field);
    return n == 8 ? field.rms : (double) field.above;
  }
  if (n == 7) {
    double deepest;
    std::string wall;
    return (double) wall_crossings(deepest, wall);
  }
  double **v = atom->v;
  double *mass = atom->mass;
  int *type = atom->type, *mask = atom->mask;
  const int nlocal = atom->nlocal;
  double local = 0.0, global = 0.0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double m = mass[type[i]];
    if (n == 2) local += 0.5 * m * (v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
    else if (n <= 5) local += m * v[i][n - 3];
    else local += 1.0;
  }
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_SUM, world);
  if (n == 2) global *= force->mvv2e;
  return global;
}

/* ---------------------------------------------------------------------- */

void FixSPHTVF::grow_arrays(int nmax)
{
  memory->grow(vaux, nmax, 3, "sph/tvf:vaux");
  memory->grow(kick, nmax, NKICK, "sph/tvf:kick");
}

void FixSPHTVF::copy_arrays(int i, int j, int /*delflag*/)
{
  for (int k = 0; k < 3; k++) vaux[j][k] = vaux[i][k];
  for (int k = 0; k < NKICK; k++) kick[j][k] = kick[i][k];
}

void FixSPHTVF::set_arrays(int i)
{
  for (int k = 0; k < 3; k++) vaux[i][k] = atom->v[i][k];
  for (int k = 0; k < NKICK; k++) kick[i][k] = 0.0;
}

int FixSPHTVF::pack_exchange(int i, double *buf)
{
  int m = 0;
  for (int k = 0; k < 3; k++) buf[m++] = vaux[i][k];
  for (int k = 0; k < NKICK; k++) buf[m++] = kick[i][k];
  return m;
}

int FixSPHTVF::unpack_exchange(int nlocal, double *buf)
{
  int m = 0;
  for (int k = 0; k < 3; k++) vaux[nlocal][k] = buf[m++];
  for (int k = 0; k < NKICK; k++) kick[nlocal][k] = buf[m++];
  return m;
}

int FixSPHTVF::pack_restart(int i, double *buf)
{
  int m = 0;
  buf[m++] = NRESTART + 1;
  for (int k = 0; k < 3; k++) buf[m++] = vaux[i][k];
  for (int k = 0; k < NKICK; k++) buf[m++] = kick[i][k];
  return m;
}

void FixSPHTVF::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  for (int k = 0; k < 3; k++) vaux[nlocal][k] = extra[nlocal][m++];
  for (int k = 0; k < NKICK; k++) kick[nlocal][k] = extra[nlocal][m++];
}

int FixSPHTVF::size_restart(int /*nlocal*/)
{
  return NRESTART + 1;
}

int FixSPHTVF::maxsize_restart()
{
  return NRESTART + 1;
}

void FixSPHTVF::write_restart(FILE *fp)
{
  if (comm->me == 0) {
    double list[2] = {1.0, (double) vaux_valid};
    int size = 2 * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), 2, fp);
  }
}

void FixSPHTVF::restart(char *buf)
{
  auto list = (double *) buf;
  restored = static_cast<int>(list[0]);
  vaux_valid = static_cast<int>(list[1]);
}

int FixSPHTVF::pack_forward_comm(int n, int *list, double *buf, int /*pbc_flag*/, int * /*pbc*/)
{
  double *rho = atom->rho;
  const int dim3 = domain->dimension == 3;
  int m = 0;
  for (int i = 0; i < n; i++) {
    const int j = list[i];
    buf[m++] = rho[j];
    buf[m++] = vaux[j][0];
    buf[m++] = vaux[j][1];
    if (dim3) buf[m++] = vaux[j][2];
  }
  return m;
}

void FixSPHTVF::unpack_forward_comm(int n, int first, double *buf)
{
  double *rho = atom->rho;
  const int dim3 = domain->dimension == 3;
  int m = 0;
  const int last = first + n;
  for (int i = first; i < last; i++) {
    rho[i] = buf[m++];
    vaux[i][0] = buf[m++];
    vaux[i][1] = buf[m++];
    vaux[i][2] = dim3 ? buf[m++] : 0.0;    // 2D: no z velocity (enforce2d)
  }
}

double FixSPHTVF::memory_usage()
{
  // the boundary pairs belong to the pair style (its memory_usage)
  return (double) atom->nmax * (3 + NKICK) * sizeof(double) + (double) bsum_nmax * BS_N * sizeof(double);
}
