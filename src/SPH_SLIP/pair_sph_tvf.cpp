/* ----------------------------------------------------------------------
   SPH_SLIP package for LAMMPS: pair style sph/tvf
   See doc/pair_sph_tvf.rst and METHOD section 2.
------------------------------------------------------------------------- */

#include "pair_sph_tvf.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_rigid_ellipse.h"
#include "fix_sph_tvf.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "sph_contact.h"
#include "sph_slip_compat.h"
#include "sph_slip_parse.h"
#include "update.h"

#include <cmath>
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <string>

using namespace LAMMPS_NS;

// simd/layout value: -1 auto, 0 list, 1 clusters, -2 unknown
static int parse_layout(const char *s)
{
  if (strcmp(s, "auto") == 0) return -1;
  if (strcmp(s, "list") == 0) return 0;
  if (strcmp(s, "clusters") == 0) return 1;
  return -2;
}

/* ---------------------------------------------------------------------- */

PairSPHTVF::PairSPHTVF(LAMMPS *lmp) :
    Pair(lmp), bgforce(nullptr), lever(nullptr), eta(nullptr), nmax(0), rhosum(nullptr), comm_mode(0),
    staged(0), fix_tvf(nullptr), adata(nullptr), acc(nullptr), gcache(nullptr), gcache_max(0),
    gcache_valid(0), gcache_use(0), gcache_step(-1), gcache_build(-1), gcache_prune(-1)
{
  prune_count = 0;
  prune_skin = 0.0;
  prune_request = -1.0;
  prune_stale = 1;
  prune_cbody = prune_cwall = 0;
  prune_checked = -1;
  pl_nmax = pl_nall = 0;
  pl_pmax = 0;
  pl_num = pl_pairs = pl_bnear = nullptr;
  pl_x = nullptr;
  bf_bits = 0;
  bf_stale = 1;
  simd_request = SPHSimd::AUTO;
  simd_variant = SPHSimd::SCALAR;
  simd_logged = -1;
  simd_sum_request = -1;
  simd_ordered = 0;
  layout_request = -1;
  layout_clusters = 0;
  cl_ncalls = cl_g_step = cl_g_build = -1;
  cl_builds = 0;
  cl_nall = -1;
  cl_g_valid = 0;
  cl_stale = 1;
  cl_sparse = 0;
  simd_cj = simd_cnum = nullptr;
  simd_cg = nullptr;
  simd_cmax = 0;
  simd_cnum_max = 0;
  restartinfo = 1;
  single_enable = 0;
  comm_reverse = 3;
  pb = -1.0;
  cut_global = 0.0;
  kernel_type = SPHKernel::QUINTIC;
}

PairSPHTVF::~PairSPHTVF()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(eta);
  }
  memory->destroy(bgforce);
  memory->destroy(lever);
  memory->destroy(rhosum);
  memory->destroy(adata);
  memory->destroy(acc);
  memory->destroy(gcache);
  memory->destroy(simd_cj);
  memory->destroy(simd_cg);
  memory->destroy(simd_cnum);
  memory->destroy(pl_num);
  memory->destroy(pl_pairs);
  memory->destroy(pl_bnear);
  memory->destroy(pl_x);
}

/* ---------------------------------------------------------------------- */

void PairSPHTVF::allocate()
{
  allocated = 1;
  const int n = atom->ntypes;
  memory->create(setflag, n + 1, n + 1, "pair:setflag");
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) setflag[i][j] = 0;
  memory->create(cutsq, n + 1, n + 1, "pair:cutsq");
  memory->create(eta, n + 1, n + 1, "pair:eta");
}

void PairSPHTVF::grow(int n)
{
  nmax = n;
  memory->destroy(bgforce);
  memory->destroy(lever);
  memory->destroy(rhosum);
  memory->create(bgforce, nmax, 3, "sph/tvf:bgforce");
  memory->create(lever, nmax, "sph/tvf:lever");
  // one more record, accumulator and sum: the padding entry at index nall
  // of the vectorised kernels (pad_record)
  memory->create(rhosum, nmax + 1, "sph/tvf:rhosum");
  memory->destroy(adata);
  memory->destroy(acc);
  memory->create(adata, (bigint) (nmax + 1) * Layout<3>::SIZE, "sph/tvf:adata");
  memory->create(acc, (bigint) (nmax + 1) * Layout<3>::ASIZE, "sph/tvf:acc");
}

/* ----------------------------------------------------------------------
   pair_style sph/tvf cutoff c value [rho0 value] [pb value] [chi value]
                      [delta value] [kernel quintic|wendland/c2|wendland/c4]
                      [simd auto|scalar|avx2|avx512] [simd/sum lanes|ordered]
                      [simd/layout auto|list|clusters] [prune auto|no|value]
------------------------------------------------------------------------- */

void PairSPHTVF::settings(int narg, char **arg)
{
  if (narg < 1) error->all(FLERR, "Illegal pair_style sph/tvf command: expected a cutoff");
  cut_global = SPHSlipParse::finite(FLERR, "Pair sph/tvf", arg[0], lmp);
  if (cut_global <= 0.0) error->all(FLERR, "Pair style sph/tvf: cutoff {} must be > 0", arg[0]);
  eos.rho0 = 1.0;
  eos.c = -1.0;
  eos.chi = 0.0;
  pb = -1.0;
  delta = 0.0;
  kernel_type = SPHKernel::QUINTIC;
  simd_request = SPHSimd::AUTO;
  simd_sum_request = -1;
  layout_request = -1;
  prune_request = -1.0;

  int iarg = 1;
  while (iarg < narg) {
    if (iarg + 2 > narg)
      error->all(FLERR, "Illegal pair_style sph/tvf command: keyword {} needs a value", arg[iarg]);
    const char *key = arg[iarg], *val = arg[iarg + 1];
    if (strcmp(key, "c") == 0) {
      eos.c = SPHSlipParse::finite(FLERR, "Pair sph/tvf", val, lmp);
      if (eos.c <= 0.0) error->all(FLERR, "Pair style sph/tvf: sound speed c {} must be > 0", val);
    } else if (strcmp(key, "rho0") == 0) {
      eos.rho0 = SPHSlipParse::finite(FLERR, "Pair sph/tvf", val, lmp);
      if (eos.rho0 <= 0.0) error->all(FLERR, "Pair style sph/tvf: rho0 {} must be > 0", val);
    } else if (strcmp(key, "pb") == 0) {
      pb = SPHSlipParse::finite(FLERR, "Pair sph/tvf", val, lmp);
      if (pb < 0.0) error->all(FLERR, "Pair style sph/tvf: background pressure pb {} must be >= 0", val);
    } else if (strcmp(key, "chi") == 0) {
      eos.chi = SPHSlipParse::finite(FLERR, "Pair sph/tvf", val, lmp);
    } else if (strcmp(key, "delta") == 0) {
      delta = SPHSlipParse::finite(FLERR, "Pair sph/tvf", val, lmp);
      if (delta < 0.0) error->all(FLERR, "Pair style sph/tvf: density diffusion delta {} must be >= 0", val);
    } else if (strcmp(key, "kernel") == 0) {
      kernel_type = SPHKernel::parse(val);
      if (kernel_type < 0)
        error->all(FLERR,
                   "Pair style sph/tvf: unknown kernel {} (quintic, wendland/c2, wendland/c4)", val);
    } else if (strcmp(key, "simd") == 0) {
      simd_request = SPHSimd::parse(val);
      if (simd_request < SPHSimd::AUTO)
        error->all(FLERR, "Pair style sph/tvf: unknown simd variant {} (auto, scalar, portable, avx2, avx512)", val);
      check_simd(simd_request, val, nullptr);
    } else if (strcmp(key, "simd/sum") == 0) {
      simd_sum_request = SPHSimd::parse_sum(val);
      if (simd_sum_request < 0)
        error->all(FLERR, "Pair style sph/tvf: simd/sum {} must be lanes or ordered", val);
    } else if (strcmp(key, "simd/layout") == 0) {
      layout_request = parse_layout(val);
      if (layout_request < -1)
        error->all(FLERR, "Pair style sph/tvf: simd/layout {} must be auto, list or clusters", val);
    } else if (strcmp(key, "prune") == 0) {
      if (strcmp(val, "auto") == 0) prune_request = -1.0;
      else if (strcmp(val, "no") == 0) prune_request = 0.0;
      else {
        if (!utils::is_double(val))
          error->all(FLERR, "Pair style sph/tvf: prune {} must be auto, no or a distance > 0", val);
        prune_request = SPHSlipParse::finite(FLERR, "Pair sph/tvf", val, lmp);
        if (prune_request <= 0.0)
          error->all(FLERR, "Pair style sph/tvf: prune skin {} must be > 0 (or auto, no)", val);
      }
    } else
      error->all(FLERR, "Illegal pair_style sph/tvf command: unknown keyword {}", key);
    iarg += 2;
  }
  if (eos.c <= 0.0) error->all(FLERR, "Pair style sph/tvf: the sound speed keyword c is required");
  if (pb < 0.0) pb = eos.rho0 * eos.c * eos.c;    // METHOD default p_b = rho0 c^2
}

/* ----------------------------------------------------------------------
   pair_coeff I J eta    (dynamic viscosity)
------------------------------------------------------------------------- */

void PairSPHTVF::coeff(int narg, char **arg)
{
  if (narg != 3) error->all(FLERR, "Incorrect args for pair_coeff sph/tvf: expected I J eta");
  if (!allocated) allocate();
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
  const double eta_one = SPHSlipParse::finite(FLERR, "Pair sph/tvf", arg[2], lmp);
  if (eta_one <= 0.0) error->all(FLERR, "Pair coeff sph/tvf: viscosity eta {} must be > 0", arg[2]);

  int count = 0;
  for (int i = ilo; i <= ihi; i++)
    for (int j = MAX(jlo, i); j <= jhi; j++) {
      eta[i][j] = eta_one;
      setflag[i][j] = 1;
      count++;
    }
  if (count == 0) error->all(FLERR, "Incorrect args for pair coefficients");
}

/* ---------------------------------------------------------------------- */

void PairSPHTVF::init_style()
{
  if (!atom->rho_flag)
    error->all(FLERR, "Pair style sph/tvf requires atom_style sph");
  if (atom->rmass_flag || !atom->mass)
    error->all(FLERR, "Pair style sph/tvf requires per-type masses");
  if (!comm->ghost_velocity)
    error->all(FLERR, "Pair style sph/tvf requires ghost velocities: use comm_modify vel yes");

  fix_tvf = FixSPHTVF::find(lmp, "Pair style sph/tvf");
  // every pass (the list's and the clusters') takes the pairs within the
  // cutoff from lists built with the skin as margin: only a check at every
  // step keeps every atom within half the skin of its position at the build.
  // LAMMPS 2021's default (delay 10) lets an SPH run with a thin skin miss
  // pairs for a few steps ("Dangerous builds" at the end of the run)
  // (check no with every 1 delay 0 rebuilds at every step: safe)
  if (comm->me == 0 && (neighbor->every > 1 || neighbor->delay > 0 || neighbor->build_once))
    error->warning(FLERR, fmt::format("Pair sph/tvf: neigh_modify every {} delay {} check {}{} can let atoms "
                                      "move past the skin between list builds, and pairs within the cutoff go "
                                      "missing; use neigh_modify every 1 delay 0 check yes",
                                      neighbor->every, neighbor->delay, neighbor->dist_check ? "yes" : "no",
                                      neighbor->build_once ? " once yes" : ""));

  kernel.set(kernel_type, domain->dimension, cut_global);
  // the bodies whose contact pairs this style evaluates (their fixes fill
  // the states in their own init(), which runs after this)
  contact_states.clear();
  for (int i = 0; i < modify->nfix; i++)
    if (auto body = dynamic_cast<FixRigidEllipse *>(modify->fix[i]))
      contact_states.push_back(body->contact_state());
  gcache_valid = 0;
  // a half list: the vector kernels update the atoms j of a chunk in one
  // pass each, which needs every j once per i (sph_simd_kernel.h)
  SPHSlipCompat::request_pair_half(neighbor, this, instance_me);

  // the pair kernel: the one asked for (settings() checked that the CPU
  // runs it); with simd auto, the environment variable SPH_SLIP_SIMD if set
  // (to run whole decks or test suites with a variant forced), else the
  // fastest this CPU runs
  simd_variant = simd_request;
  const char *from = "the simd keyword";
  if (simd_request == SPHSimd::AUTO) {
    const char *env = getenv("SPH_SLIP_SIMD");
    if (env && *env) {
      simd_variant = SPHSimd::parse(env);
      from = "SPH_SLIP_SIMD";
      if (simd_variant < SPHSimd::AUTO)
        error->all(FLERR, "Pair sph/tvf: SPH_SLIP_SIMD={}: unknown simd variant (auto, scalar, portable, avx2, avx512)", env);
      check_simd(simd_variant, env, "SPH_SLIP_SIMD");
    }
    if (simd_variant == SPHSimd::AUTO) {
      simd_variant = SPHSimd::best();
      from = "the CPU (simd auto)";
    }
  }
  // simd/sum: the keyword, else SPH_SLIP_SIMD_SUM, else lanes
  simd_ordered = simd_sum_request;
  if (simd_ordered < 0) {
    const char *env = getenv("SPH_SLIP_SIMD_SUM");
    simd_ordered = (env && *env) ? SPHSimd::parse_sum(env) : 0;
    if (simd_ordered < 0)
      error->all(FLERR, "Pair sph/tvf: SPH_SLIP_SIMD_SUM={} must be lanes or ordered", env);
  }
  // simd/layout: the keyword, else SPH_SLIP_SIMD_LAYOUT, else auto:
  // clusters where they run (a vector kernel, lane sums, one viscosity for
  // every type pair), else the list
  int layout = layout_request;
  const char *lfrom = "simd/layout";
  if (layout < 0) {
    const char *env = getenv("SPH_SLIP_SIMD_LAYOUT");
    if (env && *env) {
      layout = parse_layout(env);
      lfrom = "SPH_SLIP_SIMD_LAYOUT";
      if (layout < -1)
        error->all(FLERR, "Pair sph/tvf: SPH_SLIP_SIMD_LAYOUT={} must be auto, list or clusters", env);
    }
  }
  // the cluster list has no neigh_modify exclusions or include group, and
  // the kicked density's force loop is the scalar one on the list
  // (Neighbor::exclude is set later, in neighbor->init(): read the lists)
  // under pair_style hybrid, LAMMPS sums the fdotr virial of all sub-styles
  // from the forces, which the cluster layout cannot give (see
  // cluster_force_loop): the list there
  const int listonly = neighbor->nex_type || neighbor->nex_group || neighbor->nex_mol ||
      neighbor->includegroup || force->pair != this;
  if (layout < 0)
    layout = simd_variant != SPHSimd::SCALAR && !simd_ordered && one_viscosity() &&
        fix_tvf->staged && !listonly;
  else if (layout == 1 && !one_viscosity())
    error->all(FLERR, "Pair sph/tvf: {} clusters needs one viscosity for every type pair; use list", lfrom);
  else if (layout == 1 && !fix_tvf->staged)
    error->all(FLERR, "Pair sph/tvf: {} clusters: fix sph/tvf density kicked loops over the list; use list", lfrom);
  else if (layout == 1 && force->pair != this)
    error->all(FLERR, "Pair sph/tvf: {} clusters is not for a sub-style of pair_style hybrid (its virial "
               "is summed from the forces); use list", lfrom);
  else if (layout == 1 && listonly)
    error->all(FLERR, "Pair sph/tvf: {} clusters does not apply neigh_modify exclude or include; use list",
               lfrom);
  layout_clusters = layout == 1;
  if (layout_clusters) {
    if (simd_variant == SPHSimd::SCALAR)
      error->all(FLERR, "Pair sph/tvf: {} clusters needs a vector kernel (simd portable, avx2 or avx512), not scalar", lfrom);
    if (simd_ordered)
      error->all(FLERR, "Pair sph/tvf: {} clusters sums per lane: not with simd/sum ordered", lfrom);
  }
  cl_stale = 1;
  cl_g_valid = 0;
  const int logkey = simd_variant + 8 * simd_ordered + 64 * layout_clusters;
  if (logkey != simd_logged && comm->me == 0)
    utils::logmesg(lmp, "Pair sph/tvf: pair kernel {} ({} double{} per vector, chosen by {}{}) for the staged "
                   "density pass and force loop\n", SPHSimd::name(simd_variant), SPHSimd::width(simd_variant),
                   simd_variant == SPHSimd::SCALAR ? "" : "s", from,
                   simd_variant == SPHSimd::SCALAR ? ""
                   : simd_ordered ? "; sums in list order, bit-identical to scalar"
                   : layout_clusters ? "; sums per lane; on clusters of that many atoms (simd/layout clusters)"
                                     : "; sums per lane");
  simd_logged = logkey;

  // the pruned list pays where LAMMPS' skin is at least twice the prune
  // skin (auto: 0.1 cutoff, 0.3 dx with the quintic kernel); with a skin
  // that small the list is rebuilt about as often as it would be pruned
  const double skin = neighbor->skin;
  // with the cluster layout the pair passes do not read the pruned list
  // (only the boundary sums and the contact pass do): auto prunes nothing
  prune_skin = prune_request >= 0.0 ? prune_request
      : (!layout_clusters && skin >= 0.2 * cut_global) ? 0.1 * cut_global : 0.0;
  if (prune_request > skin)
    error->all(FLERR, "Pair style sph/tvf: prune skin {} exceeds the neighbor skin {}", prune_request, skin);
  prune_stale = 1;
  const std::string prunemsg = prune_skin > 0.0
      ? fmt::format("Pair sph/tvf: the pair passes visit LAMMPS' list pruned to cutoff + {:.6g} "
                    "(neighbor skin {:.6g}), without the boundary-boundary pairs no pass reads\n", prune_skin, skin)
      : fmt::format("Pair sph/tvf: the pair passes visit LAMMPS' list as built ({})\n",
                    prune_request == 0.0 ? "prune no"
                    : layout_clusters ? "prune auto: the cluster layout does not read a pruned list"
                                      : "prune auto: the neighbor skin is below 0.2 cutoff");
  if (comm->me == 0 && prunemsg != prune_logged) utils::logmesg(lmp, prunemsg);
  prune_logged = prunemsg;
}

/* ----------------------------------------------------------------------
   the pruned list (see pairs() in the header)
------------------------------------------------------------------------- */

// the group bits of the bodies and of the walls whose pairs the contact
// pass may evaluate (every body with contact, near a wall this step or not)
void PairSPHTVF::contact_groups(int &bodies, int &walls) const
{
  bodies = walls = 0;
  for (auto c : contact_states)
    if (c->body && c->walls) bodies |= c->body, walls |= c->walls;
}

// j's role bits that keep a listed pair (i, j) with i of mask mi: any j for
// a fluid i; else a fluid j, or the contact partners of eval_contact()
// (a body atom: the walls; a wall atom: the bodies)
static inline int pair_partners(int mi, int fbit, int bodies, int walls)
{
  if (mi & fbit) return ~0;
  return fbit | ((mi & bodies) ? walls : (mi & walls) ? bodies : 0);
}

const PairSPHTVF::PairList &PairSPHTVF::pairs()
{
  if (prune_skin <= 0.0) {
    plist.inum = list->inum;
    plist.ilist = list->ilist;
    plist.numneigh = list->numneigh;
    plist.firstneigh = list->firstneigh;
    return plist;
  }
  const int nall = atom->nlocal + atom->nghost;
  int cb, cw;
  contact_groups(cb, cw);
  int redo = prune_stale || nall != pl_nall || cb != prune_cbody || cw != prune_cwall;
  // positions do not change between the passes of one step: check once per
  // step in a run; a minimiser moves the atoms within a step: every call
  if (!redo && (update->ntimestep != prune_checked || update->whichflag != 1)) {
    prune_checked = update->ntimestep;
    double **x = atom->x;
    const double lim = 0.25 * prune_skin * prune_skin;
    for (int i = 0; i < nall && !redo; i++) {
      const double *x0 = pl_x + 3 * (bigint) i;
      const double dx = x[i][0] - x0[0], dy = x[i][1] - x0[1], dz = x[i][2] - x0[2];
      if (dx * dx + dy * dy + dz * dz > lim) redo = 1;
    }
  }
  if (redo) prune();
  return plist;
}

// the number of entries of a neighbour list (the size of the per-entry buffers)
static bigint listed_pairs(int inum, const int *ilist, const int *numneigh)
{
  bigint n = 0;
  for (int ii = 0; ii < inum; ii++) n += numneigh[ilist[ii]];
  return n;
}

void PairSPHTVF::prune()
{
  const int inum = list->inum;
  const int *ilist = list->ilist, *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  const bigint total = listed_pairs(inum, ilist, numneigh);
  if (total > pl_pmax) {
    pl_pmax = total + total / 8;
    memory->destroy(pl_pairs);
    // the vectorised pruning stores whole vectors: up to PAD past the end
    memory->create(pl_pairs, pl_pmax + SPHSimd::PAD, "sph/tvf:pl_pairs");
  }
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  if (atom->nmax > pl_nmax) {
    pl_nmax = atom->nmax;
    memory->destroy(pl_num);
    memory->destroy(pl_bnear);
    memory->destroy(pl_x);
    memory->create(pl_num, pl_nmax, "sph/tvf:pl_num");
    memory->create(pl_bnear, pl_nmax, "sph/tvf:pl_bnear");
    pl_first.assign(pl_nmax, nullptr);
    memory->create(pl_x, 3 * (bigint) pl_nmax, "sph/tvf:pl_x");
  }
  // LAMMPS allocates x as one block: index it directly
  const double *xb = atom->x[0];
  const int *mask = atom->mask;
  const int fbit = fix_tvf->groupbit;
  int cbody, cwall;
  contact_groups(cbody, cwall);
  const double rc = cut_global + prune_skin, rcsq = rc * rc;
  if (simd_variant != SPHSimd::SCALAR) {
    SPHSimd::Args a;
    a.inum = inum;
    a.ilist = ilist;
    a.numneigh = numneigh;
    a.firstneigh = firstneigh;
    a.dim = domain->dimension;
    a.cutsq = rcsq;
    a.x = xb;
    a.mask = mask;
    a.fbit = fbit;
    a.cbody = cbody;
    a.cwall = cwall;
    a.bbits = bf_bits;
    a.pl_bnear = pl_bnear;
    a.pl_out = pl_pairs;
    a.pl_num = pl_num;
    a.pl_first = pl_first.data();
    SPHSimd::prune(simd_variant, a);
  } else {
    int *out = pl_pairs;
    for (int ii = 0; ii < inum; ii++) {
      const int i = ilist[ii];
      const double *xi = xb + 3 * (bigint) i;
      const int want = pair_partners(mask[i], fbit, cbody, cwall);
      const int *jlist = firstneigh[i];
      const int jnum = numneigh[i];
      int n = 0, bits = 0;
      for (int jj = 0; jj < jnum; jj++) {
        const int jraw = jlist[jj], j = jraw & NEIGHMASK;
        const double *xj = xb + 3 * (bigint) j;
        const double dx = xi[0] - xj[0], dy = xi[1] - xj[1], dz = xi[2] - xj[2];
        const int mj = mask[j];
        bits |= mj;
        // boundary-boundary pairs: only the contact pass reads them
        const int keep = (dx * dx + dy * dy + dz * dz < rcsq) & ((mj & want) != 0);
        out[n] = jraw;    // branch-free: about a third of the pairs go
        n += keep;
      }
      pl_first[i] = out;
      pl_num[i] = n;
      pl_bnear[i] = (bits & bf_bits) != 0;
      out += n;
    }
  }
  plist.inum = inum;
  plist.ilist = list->ilist;
  plist.numneigh = pl_num;
  plist.firstneigh = pl_first.data();
  collect_boundary_pairs(plist, pl_bnear);
  double *x0 = pl_x;
  for (bigint m = 0; m < 3 * (bigint) nall; m++) x0[m] = xb[m];
  pl_nall = nall;
  prune_cbody = cbody;
  prune_cwall = cwall;
  prune_stale = 0;
  prune_checked = update->ntimestep;
  prune_count++;
}

// fix sph/tvf: LAMMPS built its list (post_neighbor, also in setup and a
// minimisation). The clusters are made now, at the positions of that build,
// which the Verlet argument of their margin (LAMMPS' skin) counts from
void PairSPHTVF::list_rebuilt()
{
  prune_stale = bf_stale = 1;
  cl_stale = 1;
  if (!(layout_clusters && staged)) return;
  // the clusters' sorting grid grows with the box of the atoms, not with
  // their number: an atom far from the others (a splash, an atom lost from
  // the fluid) would make it huge. Then this build takes the half list, on
  // every rank (the layouts communicate differently), until a build fits
  const int nall = atom->nlocal + atom->nghost;
  const double cells = SPHCluster::Clusters::cells(atom->x[0], nall, cluster_spacing(), domain->dimension);
  int sparse = !(cells <= 16.0 * nall + 1048576.0), any = 0;
  MPI_Allreduce(&sparse, &any, 1, MPI_INT, MPI_MAX, world);
  if (any && !cl_sparse && comm->me == 0)
    error->warning(FLERR, "Pair sph/tvf: the atoms span a box of {:.3g} cells of the cluster grid for {} "
                   "atoms on a rank (an atom far from the others?): the half list until a build fits",
                   cells, nall);
  cl_sparse = any;
  if (use_clusters()) update_clusters();
}

const std::vector<int> &PairSPHTVF::boundary_pairs(int bbits)
{
  const PairList &pl = pairs();
  if (!bf_stale && bbits == bf_bits) return bf_pairs;
  bf_bits = bbits;
  if (prune_skin > 0.0) prune();    // collects them (once per run: the groups are known from now on)
  else collect_boundary_pairs(pl, nullptr);
  return bf_pairs;
}

// bf_pairs from the pairs of pl, in list order. near (or null: every atom):
// a fluid atom without a neighbour of the boundary groups is skipped. The
// branches are rare, so predictable.
void PairSPHTVF::collect_boundary_pairs(const PairList &pl, const int *near)
{
  bf_pairs.clear();
  bf_stale = 0;
  const int bbits = bf_bits;
  if (!bbits) return;
  const int *mask = atom->mask;
  const int fbit = fix_tvf->groupbit, nlocal = atom->nlocal, newton = force->newton_pair;
  for (int ii = 0; ii < pl.inum; ii++) {
    const int i = pl.ilist[ii];
    const int b_i = mask[i] & bbits, fluid_i = mask[i] & fbit;
    if (!b_i && !(fluid_i && (!near || near[i]))) continue;
    const int *jlist = pl.firstneigh[i];
    const int jnum = pl.numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK, mj = mask[j];
      if (b_i && (mj & fbit)) bf_pairs.push_back(i), bf_pairs.push_back(j);
      if (fluid_i && (mj & bbits) && (newton || j < nlocal)) bf_pairs.push_back(j), bf_pairs.push_back(i);
    }
  }
}

double PairSPHTVF::init_one(int i, int j)
{
  if (setflag[i][j] == 0) {
    if (!setflag[i][i] || !setflag[j][j])
      error->all(FLERR, "Pair sph/tvf: viscosity for types {} {} not set and cannot be mixed", i, j);
    // inter-particle averaged viscosity 2 eta_i eta_j / (eta_i + eta_j)
    eta[i][j] = 2.0 * eta[i][i] * eta[j][j] / (eta[i][i] + eta[j][j]);
  }
  eta[j][i] = eta[i][j];
  return cut_global;
}

void PairSPHTVF::forget_contact(SPHContact *c)
{
  for (auto it = contact_states.begin(); it != contact_states.end();)
    it = (*it == c) ? contact_states.erase(it) : it + 1;
}

double PairSPHTVF::max_viscosity() const
{
  double emax = 0.0;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++)
      if (setflag[i][j] || (setflag[i][i] && setflag[j][j])) emax = MAX(emax, eta[i][j]);
  return emax;
}

/* ---------------------------------------------------------------------- */

void PairSPHTVF::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  if (atom->nmax > nmax) grow(atom->nmax);
  const int newton = force->newton_pair;
  // the contact pass: bodies near a wall, and the walls they can touch
  int cbodies = 0, cwalls = 0;
  for (auto c : contact_states) {
    c->pairs = 0;
    if (c->active()) {
      cbodies |= c->body;
      cwalls |= c->walls;
    }
  }
  const int dim = domain->dimension;
  pairs();    // prune first, so that the cache check below sees this step's list
  // staged: the continuity pass of this step (same positions, same list)
  // left dW/dr / r of every pair: use it (bit-identical to recomputing it)
  gcache_use = staged && gcache_valid && gcache_step == update->ntimestep &&
      gcache_build == neighbor->ncalls && gcache_prune == prune_count;
  gcache_valid = 0;

  // the vectorised force loop of the staged density (bit-identical to
  // eval<K, NEWTON, DIM, 0> with ordered sums); a step with a per-pair
  // virial tally takes the scalar loop. Not an energy tally: this style has
  // no pair energy, and LAMMPS requests one on every thermo and dump step
  // (its thermo_pe), which made the output settings change which loop ran
  // and so, with lane sums, a trajectory's round-off. The fdotr virial
  // (newton on) is computed from the forces after either loop; with newton
  // off LAMMPS asks for the per-pair tally on every thermo and dump step
  // (its thermo_press), so there the output still selects the scalar loop.
  const int simd_force = staged && simd_variant != SPHSimd::SCALAR && !vflag_either;
  if (use_clusters()) update_clusters();    // with the positions of LAMMPS' build (see list_rebuilt)
  SPHSimd::Args args;
  if (simd_force) simd_args(args);
  // one viscosity (eta_all), as init_style() found; a fix adapt may have
  // changed a pair since: then this step takes the list
  const int on_clusters = simd_force && args.eta_all >= 0.0 && use_clusters();
  if (on_clusters) {
    if (dim == 2 ? cluster_forces<2>(args, cbodies) : cluster_forces<3>(args, cbodies)) return;
  } else {
    if (dim == 2) gather<2>(nall);
    else gather<3>(nall);
    if (simd_force) {
      args.acc = acc;
      args.use_gcache = gcache_use;
      SPHSimd::force(simd_variant, args);
    }
  }
  cl_g_valid = 0;

#define SPH_TVF_EVAL2(K, N, D)                                            \
  if (simd_force) {                                                       \
  } else if (staged) eval<K, N, D, 0>(nlocal);                            \
  else eval<K, N, D, 1>(nlocal);
#define SPH_TVF_EVAL(K)                                                   \
  if (dim == 2) { if (newton) { SPH_TVF_EVAL2(K, 1, 2) } else { SPH_TVF_EVAL2(K, 0, 2) } } \
  else { if (newton) { SPH_TVF_EVAL2(K, 1, 3) } else { SPH_TVF_EVAL2(K, 0, 3) } }          \
  if (cbodies) {                                                          \
    if (dim == 2) newton ? eval_contact<K, 1, 2>(nlocal, cbodies, cwalls, on_clusters)   \
                         : eval_contact<K, 0, 2>(nlocal, cbodies, cwalls, on_clusters);  \
    else newton ? eval_contact<K, 1, 3>(nlocal, cbodies, cwalls, on_clusters)            \
                : eval_contact<K, 0, 3>(nlocal, cbodies, cwalls, on_clusters);           \
  }
  switch (kernel.type) {
    case SPHKernel::QUINTIC: SPH_TVF_EVAL(SPHKernel::Quintic); break;
    case SPHKernel::WENDLAND_C2: SPH_TVF_EVAL(SPHKernel::WendlandC2); break;
    default: SPH_TVF_EVAL(SPHKernel::WendlandC4);
  }
#undef SPH_TVF_EVAL
#undef SPH_TVF_EVAL2

  if (dim == 2) scatter<2>(newton ? nall : nlocal);
  else scatter<3>(newton ? nall : nlocal);

  if (newton) {
    comm_mode = 0;
    comm_reverse = 3;
    SPHSlipCompat::reverse_comm(comm, this);
  }
  if (vflag_fdotr && !on_clusters) virial_fdotr_compute();
}

/* ----------------------------------------------------------------------
   per-atom work once per atom (local + ghost), not per pair
------------------------------------------------------------------------- */

template <int DIM> void PairSPHTVF::gather(int nall)
{
  using L = Layout<DIM>;
  double **x = atom->x, **v = atom->v, **vaux = fix_tvf->vaux;
  double *rho = atom->rho, *mass = atom->mass;
  int *type = atom->type, *mask = atom->mask;
  const int fluidbit = fix_tvf->groupbit;
  const int transport = fix_tvf->transport;
  for (int i = 0; i < nall; i++) {
    double *a = adata + (bigint) i * L::SIZE;
    const int fluid = (mask[i] & fluidbit) ? 1 : 0;
    a[L::RHO] = rho[i];
    a[L::P] = eos.pressure(rho[i]);
    // the sign is the role (from the group, never from the density)
    const double vol = mass[type[i]] / fabs(rho[i]);
    a[L::VOL] = fluid ? vol : -vol;
    for (int k = 0; k < DIM; k++) {
      a[L::X + k] = x[i][k];
      a[L::VCONT + k] = v[i][k];
      if (fluid) {
        a[L::VVISC + k] = v[i][k];
        a[L::RV + k] = 0.5 * rho[i] * v[i][k];    // 1/2 of the A-term average
        a[L::DVT + k] = transport ? vaux[i][k] - v[i][k] : 0.0;
      } else {
        a[L::VVISC + k] = vaux[i][k];
        a[L::RV + k] = a[L::DVT + k] = 0.0;
      }
    }
  }
  for (bigint m = 0; m < (bigint) nall * L::ASIZE; m++) acc[m] = 0.0;
  pad_record<DIM, L>(nall);
}

// the padding record (finite values: a boundary atom at rest at the
// origin) and accumulator at index nall, where the vectorised kernels point
// the lanes past a neighbour list's end and the masked lanes
template <int DIM, class R> void PairSPHTVF::pad_record(int nall)
{
  double *a = adata + (bigint) nall * R::SIZE;
  for (int k = 0; k < R::SIZE; k++) a[k] = 0.0;
  a[R::RHO] = eos.rho0;
  a[R::VOL] = -1.0;    // a boundary atom
  for (int k = 0; k < Layout<DIM>::ASIZE; k++) acc[(bigint) nall * Layout<DIM>::ASIZE + k] = 0.0;
  rhosum[nall] = 0.0;
}

// a variant asked for by the keyword (via null) or the environment variable
// `via`: it must be compiled in and run on this CPU (auto always does)
void PairSPHTVF::check_simd(int v, const char *val, const char *via)
{
  if (v == SPHSimd::AUTO) return;
  const std::string tag = via ? fmt::format(" ({})", via) : std::string();
  if (!SPHSimd::compiled(v))
    error->all(FLERR, "Pair sph/tvf: simd {}{}: this build has no {} kernel ({})", val, tag, val,
               v == SPHSimd::PORTABLE ? "GCC only" : "x86-64 and GCC only");
  if (!SPHSimd::supported(v))
    error->all(FLERR, "Pair sph/tvf: simd {} ({}width {}): this CPU does not support it", val,
               via ? fmt::format("{}, ", via) : std::string(), SPHSimd::width(v));
}

void PairSPHTVF::simd_args(SPHSimd::Args &a)
{
  const PairList &pl = pairs();
  a.inum = pl.inum;
  a.ilist = pl.ilist;
  a.numneigh = pl.numneigh;
  a.firstneigh = pl.firstneigh;
  a.nlocal = atom->nlocal;
  a.dummy = atom->nlocal + atom->nghost;
  a.kernel = kernel.type;
  a.dim = domain->dimension;
  a.newton = force->newton_pair;
  a.ordered = simd_ordered;
  a.adata = adata;
  a.acc = nullptr;
  a.rhosum = rhosum;
  a.gcache = gcache;
  a.use_gcache = 0;
  a.cj = simd_cj;
  a.cg = simd_cg;
  a.cnum = simd_cnum;
  a.type = atom->type;
  a.eta = eta;
  a.eta_all = eta[1][1];
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = 1; j <= atom->ntypes; j++)
      if (eta[i][j] != a.eta_all) a.eta_all = -1.0;
  if (!(a.eta_all >= 0.0)) a.eta_all = -1.0;
  a.mass = atom->mass;
  a.mass_all = -1.0;    // density_summation() sets it
  a.cutsq = cut_global * cut_global;
  a.hinv = 1.0 / kernel.h;
  a.dnorm = kernel.dnorm;
  a.pb = pb;
  a.ddiff = 2.0 * delta * kernel.h * eos.c;
  a.nco = clusters.nco;
  a.cnreal = clusters.nreal.data();
  a.cfirst = clusters.first.data();
  a.clist = clusters.list.data();
  a.crec = clusters.rec.data();
  a.cacc = clusters.acc.data();
  a.cgs = clusters.g.data();
  a.cgm = clusters.gmask.data();
  a.crows = clusters.rows.data();
  a.cvir = nullptr;
  a.use_cgs = 0;
}

/* ----------------------------------------------------------------------
   the cluster layout (simd/layout clusters; sph_cluster.h)
------------------------------------------------------------------------- */

// this step's staged passes run on clusters (the kicked density keeps the list)
int PairSPHTVF::use_clusters()
{
  return layout_clusters && staged && !cl_sparse;
}

// one viscosity for every type pair, as init_one() will set them (the
// cluster force loop has no per-pair lookup); called from init_style(),
// before init_one(): the unset pairs are mixed here as there
int PairSPHTVF::one_viscosity() const
{
  const int n = atom->ntypes;
  double first = -1.0;
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) {
      double e;
      if (setflag[i][j]) e = eta[i][j];
      else if (setflag[i][i] && setflag[j][j]) e = 2.0 * eta[i][i] * eta[j][j] / (eta[i][i] + eta[j][j]);
      else return 0;    // init_one() stops with its own message
      if (first < 0.0) first = e;
      else if (e != first) return 0;
    }
  return 1;
}

// the particle spacing sets the rows' height (two spacings): the square
// (3D: cube) root of the mean volume m / rho0 of the owned fluid atoms (a
// 2D mass is per unit depth), else of the box's area (volume) per atom
double PairSPHTVF::cluster_spacing() const
{
  const int nlocal = atom->nlocal, dim = domain->dimension;
  const int *mask = atom->mask, *type = atom->type, fbit = fix_tvf->groupbit;
  double vsum = 0.0;
  int nf = 0;
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & fbit) vsum += atom->mass[type[i]] / eos.rho0, nf++;
  const double vatom = nf ? vsum / nf
                          : domain->xprd * domain->yprd * (dim == 3 ? domain->zprd : 1.0) /
          (double) MAX(atom->natoms, (bigint) 1);
  return dim == 3 ? cbrt(vatom) : sqrt(vatom);
}

// rebuilt with LAMMPS' list (new atom indices; positions then, with
// LAMMPS' skin as the margin: LAMMPS rebuilds before any atom has moved half
// of it). Not with the pruned list: its more frequent rebuilds cost more
// than the pairs they save here (doc/speed.rst, "The cluster layout")
void PairSPHTVF::update_clusters()
{
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  if (!cl_stale && cl_ncalls == neighbor->ncalls && cl_nall == nall) return;
  const int w = SPHSimd::width(simd_variant), dim = domain->dimension;
  const int *mask = atom->mask, fbit = fix_tvf->groupbit;
  cl_fluid.resize(nall);
  for (int i = 0; i < nall; i++) cl_fluid[i] = (mask[i] & fbit) ? 1 : 0;
  const double spacing = cluster_spacing();
  // the margin: LAMMPS' skin holds from the positions of its last build.
  // The first call after a build is at them (the build's step, before any
  // pass); a later one (the roles changed: 'run N pre no' after an unfix,
  // no build) adds twice the largest move since, as two atoms may have
  // approached by that much more
  const double *x = atom->x[0];
  double moved = 0.0;
  if (cl_ncalls != neighbor->ncalls) {
    cl_xbuild.assign(x, x + 3 * (size_t) nall);
  } else if (cl_xbuild.size() == 3 * (size_t) nall) {
    double m2 = 0.0;
    for (int i = 0; i < nall; i++) {
      double d2 = 0.0;
      for (int k = 0; k < dim; k++) {
        const double d = x[3 * (bigint) i + k] - cl_xbuild[3 * (size_t) i + k];
        d2 += d * d;
      }
      m2 = MAX(m2, d2);
    }
    moved = sqrt(m2);
  } else
    moved = neighbor->skin;    // atoms came or went without a build: a skin more
  clusters.assign(x, cl_fluid.data(), nlocal, nall, w, spacing, dim);
  clusters.pairs(x, cut_global + neighbor->skin + 2.0 * moved);
  const size_t slots = (size_t) clusters.nc * w;
  const int nf_rec = dim == 3 ? SPHCluster::FRec<3>::NF : SPHCluster::FRec<2>::NF;
  const int nacc = dim == 3 ? SPHCluster::Acc<3>::NA : SPHCluster::Acc<2>::NA;
  static_assert(SPHCluster::CRec<3>::NF <= SPHCluster::FRec<3>::NF && SPHCluster::CRec<2>::NF <= SPHCluster::FRec<2>::NF,
                "records share the buffer");
  clusters.rec.resize(slots * nf_rec + SPHSimd::PAD);
  clusters.acc.resize(slots * nacc + SPHSimd::PAD);
  // packed dW/dr / r: at most w per row the row mask lets a pass evaluate
  // (0.57 of the rows on a jittered lattice), not w x w per cluster pair
  size_t gmax = 0;
  for (const unsigned char m : clusters.rows) gmax += (size_t) __builtin_popcount(m) * w;
  clusters.g.resize(gmax + SPHSimd::PAD);
  clusters.gmask.resize((size_t) clusters.npairs() * w);
  cl_ncalls = neighbor->ncalls;
  cl_nall = nall;
  cl_stale = 0;
  cl_builds++;
}

// the force loop on clusters (compute(), args set): its virial, and its
// sums to the atoms. Returns 1 when they are complete (no contact pass:
// compute() has nothing left to do), else 0 with them in the per-atom
// accumulators, for the contact pass and scatter()
template <int DIM> int PairSPHTVF::cluster_forces(SPHSimd::Args &args, int bodies)
{
  using L = Layout<DIM>;
  using A = SPHCluster::Acc<DIM>;
  constexpr int NA = A::NA;
  static_assert(NA == L::ASIZE && A::F == L::F && A::T == L::DRHO && A::FB == L::FB, "accumulator order");
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  pack_force_records<DIM>();
  args.use_cgs = cl_g_valid && cl_g_step == update->ntimestep && cl_g_build == cl_builds;
  const int w = clusters.w;
  std::fill(clusters.acc.begin(), clusters.acc.begin() + (size_t) clusters.nco * NA * w, 0.0);
  // the virial from the pairs (fdotr cannot give it here: see
  // cluster_force_loop); the contact pass adds its own
  double vir[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  if (vflag_fdotr) args.cvir = vir;
  SPHSimd::cluster_force(simd_variant, args);
  if (vflag_fdotr)
    for (int k = 0; k < 6; k++) virial[k] += vir[k];
  cl_g_valid = 0;
  const double *ca = clusters.acc.data();
  const int *atom_of = clusters.atom.data(), *nreal = clusters.nreal.data();
  if (!bodies) {
    // no contact pass: the sums of each owned atom are complete here (a
    // ghost's are made on its owner's rank), so they go straight to f,
    // the background force and the lever torque, as scatter() sets them,
    // and the ghosts' are zero: no records, no accumulators per atom, no
    // reverse communication
    double *f = atom->f[0], *fb = bgforce[0];    // contiguous (see pack_sum_records)
    const int *mask = atom->mask, fbit = fix_tvf->groupbit;
    for (int c = 0; c < clusters.nco; c++) {
      const double *cc = ca + (size_t) c * NA * w;
      for (int l = 0; l < nreal[c]; l++) {
        const int i = atom_of[(size_t) c * w + l];
        for (int k = 0; k < DIM; k++) {
          f[3 * (bigint) i + k] += cc[(A::F + k) * w + l];
          fb[3 * (bigint) i + k] = cc[(A::FB + k) * w + l];
        }
        if (DIM == 2) fb[3 * (bigint) i + 2] = 0.0;
        lever[i] = (DIM == 3 || (mask[i] & fbit)) ? 0.0 : cc[A::T * w + l];
      }
    }
    for (int i = nlocal; i < nall; i++) {
      bgforce[i][0] = bgforce[i][1] = bgforce[i][2] = 0.0;
      lever[i] = 0.0;
    }
    return 1;
  }
  // the contact pass adds to the per-atom accumulators
  gather<DIM>(nall);
  for (int c = 0; c < clusters.nco; c++) {
    const double *cc = ca + (size_t) c * NA * w;
    for (int l = 0; l < nreal[c]; l++) {
      double *ai = acc + (bigint) atom_of[(size_t) c * w + l] * NA;
      for (int k = 0; k < NA; k++) ai[k] += cc[k * w + l];
    }
  }
  return 0;
}

// the passes with one sum per atom on clusters (density 0: continuity, 1:
// density summation, args.mass_all set): the continuity records packed,
// the pass, its sums added to rhosum of the owned atoms (complete on this
// rank: no reverse communication), dW/dr / r left for this step's force loop
void PairSPHTVF::cluster_sums(SPHSimd::Args &args, int density)
{
  update_clusters();
  if (domain->dimension == 2) pack_sum_records<2>();
  else pack_sum_records<3>();
  const double mass_all = args.mass_all;
  simd_args(args);
  args.mass_all = mass_all;
  const int w = clusters.w;
  std::fill(clusters.acc.begin(), clusters.acc.begin() + (size_t) clusters.nco * w, 0.0);
  if (density) SPHSimd::cluster_density(simd_variant, args);
  else SPHSimd::cluster_continuity(simd_variant, args);
  const double *ca = clusters.acc.data();
  for (int c = 0; c < clusters.nco; c++)
    for (int l = 0; l < clusters.nreal[c]; l++) rhosum[clusters.atom[(size_t) c * w + l]] += ca[(size_t) c * w + l];
  cl_g_valid = 1;
  cl_g_step = update->ntimestep;
  cl_g_build = cl_builds;
}

// the records of the clusters (structure of arrays, sph_cluster.h) straight
// from the atom arrays, with what gather_continuity() and gather() compute
// per atom; padding slots: far away, at rest, a boundary atom. fill(r, l, i)
// writes slot l of the records r of one cluster (NF x w), atom i or -1.
// The per-atom arrays of 3 doubles are read by their contiguous storage: no
// pointer row per atom to load (LAMMPS' memory->create/grow layout)
template <int NF, class Fill> static void pack_records(SPHCluster::Clusters &cl, Fill fill)
{
  const int w = cl.w;
  double *rec = cl.rec.data();
  const int *atom_of = cl.atom.data();
  for (int c = 0; c < cl.nc; c++)
    for (int l = 0; l < w; l++) fill(rec + (size_t) c * NF * w, l, atom_of[(size_t) c * w + l]);
}

template <int DIM> void PairSPHTVF::pack_sum_records()
{
  using R = SPHCluster::CRec<DIM>;
  const int w = clusters.w;
  const double *x = atom->x[0], *v = atom->v[0];
  const double *rho = atom->rho, *mass = atom->mass;
  const int *type = atom->type, *mask = atom->mask, fbit = fix_tvf->groupbit;
  const double rho0 = eos.rho0;
  pack_records<R::NF>(clusters, [&](double *r, int l, int i) {
    if (i < 0) {
      for (int k = 0; k < DIM; k++) {
        r[(R::X + k) * w + l] = SPHCluster::FAR;
        r[(R::V + k) * w + l] = 0.0;
      }
      r[R::RHO * w + l] = rho0;
      r[R::VOL * w + l] = -1.0;
      return;
    }
    for (int k = 0; k < DIM; k++) {
      r[(R::X + k) * w + l] = x[3 * (bigint) i + k];
      r[(R::V + k) * w + l] = v[3 * (bigint) i + k];
    }
    r[R::RHO * w + l] = rho[i];
    const double vol = mass[type[i]] / fabs(rho[i]);    // sign = role (group)
    r[R::VOL * w + l] = (mask[i] & fbit) ? vol : -vol;
  });
}

template <int DIM> void PairSPHTVF::pack_force_records()
{
  using R = SPHCluster::FRec<DIM>;
  const int w = clusters.w;
  const double *x = atom->x[0], *v = atom->v[0], *vaux = fix_tvf->vaux[0];
  const double *rho = atom->rho, *mass = atom->mass;
  const int *type = atom->type, *mask = atom->mask, fbit = fix_tvf->groupbit;
  const int transport = fix_tvf->transport;
  const SPHSlip::EOS e = eos;
  pack_records<R::NF>(clusters, [&](double *r, int l, int i) {
    if (i < 0) {
      for (int k = 0; k < DIM; k++) {
        r[(R::X + k) * w + l] = SPHCluster::FAR;
        r[(R::VV + k) * w + l] = r[(R::RV + k) * w + l] = r[(R::DT + k) * w + l] = 0.0;
      }
      r[R::RHO * w + l] = e.rho0;
      r[R::P * w + l] = 0.0;
      r[R::VOL * w + l] = -1.0;
      return;
    }
    const int fluid = (mask[i] & fbit) ? 1 : 0;
    const double *xi = x + 3 * (bigint) i, *vi = v + 3 * (bigint) i, *ui = vaux + 3 * (bigint) i;
    r[R::RHO * w + l] = rho[i];
    r[R::P * w + l] = e.pressure(rho[i]);
    const double vol = mass[type[i]] / fabs(rho[i]);
    r[R::VOL * w + l] = fluid ? vol : -vol;
    for (int k = 0; k < DIM; k++) {
      r[(R::X + k) * w + l] = xi[k];
      if (fluid) {
        r[(R::VV + k) * w + l] = vi[k];
        r[(R::RV + k) * w + l] = 0.5 * rho[i] * vi[k];    // 1/2 of the A-term average
        r[(R::DT + k) * w + l] = transport ? ui[k] - vi[k] : 0.0;
      } else {
        r[(R::VV + k) * w + l] = ui[k];
        r[(R::RV + k) * w + l] = r[(R::DT + k) * w + l] = 0.0;
      }
    }
  });
}

// add the accumulators to f and drho, and set the background force and the
// lever torque. A boundary atom has no continuity equation, so in 2D the
// pair loop accumulates its lever torque in its DRHO slot (an accumulator of
// the loop only); here it goes to lever[] (reverse-communicated).
template <int DIM> void PairSPHTVF::scatter(int n)
{
  using L = Layout<DIM>;
  double **f = atom->f;
  double *drho = atom->drho;
  for (int i = 0; i < n; i++) {
    const double *a = acc + (bigint) i * L::ASIZE;
    const int fluid = adata[(bigint) i * L::SIZE + L::VOL] > 0.0;
    for (int k = 0; k < DIM; k++) {
      f[i][k] += a[L::F + k];
      bgforce[i][k] = a[L::FB + k];
    }
    if (DIM == 2) bgforce[i][2] = 0.0;
    lever[i] = (DIM == 2 && !fluid) ? a[L::DRHO] : 0.0;
    if (fluid || DIM == 3) drho[i] += a[L::DRHO];
  }
}

/* ----------------------------------------------------------------------
   the pair loop: momentum (pressure, viscous, A-term), background-pressure
   force and, with CONT (density kicked), continuity with optional density
   diffusion; without it (density staged) continuity() ran before the force
   and left dW/dr / r of every pair. Every term is antisymmetric in i,j, so
   momentum is conserved pairwise.
------------------------------------------------------------------------- */

template <class K, int NEWTON, int DIM, int CONT> void PairSPHTVF::eval(int nlocal)
{
  using L = Layout<DIM>;
  int *type = atom->type;
  const double cutsq_g = cut_global * cut_global;
  const double hinv = 1.0 / kernel.h, dnorm = kernel.dnorm;
  const double pbg = pb;
  const double ddiff = 2.0 * delta * kernel.h * eos.c;

  const PairList &pl = pairs();
  const int inum = pl.inum;
  int *ilist = pl.ilist, *numneigh = pl.numneigh;
  int **firstneigh = pl.firstneigh;
  const double *gc = (!CONT && gcache_use) ? gcache : nullptr;
  bigint pair_at = 0;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double *ai = adata + (bigint) i * L::SIZE;
    const double *etai = eta[type[i]];
    const int fluid_i = ai[L::VOL] > 0.0;
    const double rho_i = ai[L::RHO], p_i = ai[L::P], vol_i = fabs(ai[L::VOL]);
    const double volsq_i = vol_i * vol_i;
    double fi[DIM], bi[DIM], dri = 0.0;
    for (int k = 0; k < DIM; k++) fi[k] = bi[k] = 0.0;
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double *aj = adata + (bigint) j * L::SIZE;
      if (!fluid_i && aj[L::VOL] < 0.0) continue;    // boundary-boundary: see eval_contact()
      double d[DIM], rsq = 0.0;
      for (int k = 0; k < DIM; k++) {
        d[k] = ai[L::X + k] - aj[L::X + k];
        rsq += d[k] * d[k];
      }
      // everything in terms of d = x_i - x_j and g = dW/dr / r (saves the unit vector)
      double g;
      if (!CONT && gc) {
        g = gc[pair_at + jj];    // 0 beyond the cutoff: every term below is prop. to g
        if (g == 0.0) continue;
      } else {
        if (rsq >= cutsq_g) continue;
        const double r = sqrt(rsq);
        g = dnorm * K::deriv(r * hinv) / r;
      }
      const double rho_j = aj[L::RHO], vol_j = fabs(aj[L::VOL]);
      double dti = 0.0, dtj = 0.0, vce = 0.0;
      for (int k = 0; k < DIM; k++) {
        dti += ai[L::DVT + k] * d[k];
        dtj += aj[L::DVT + k] * d[k];
        if (CONT) vce += (ai[L::VCONT + k] - aj[L::VCONT + k]) * d[k];
      }
      vce *= g;
      const double s = (volsq_i + vol_j * vol_j) * g;
      const double pij = (rho_j * p_i + rho_i * aj[L::P]) / (rho_i + rho_j);
      const double eta_ij = etai[type[j]];
      const double sb = -pbg * s;
      double F[DIM];
      for (int k = 0; k < DIM; k++)
        F[k] = s * (-pij * d[k] + eta_ij * (ai[L::VVISC + k] - aj[L::VVISC + k]) +
                    ai[L::RV + k] * dti + aj[L::RV + k] * dtj);
      // delta-SPH density diffusion: delta h c laplacian(rho)
      const double dd = (CONT && ddiff != 0.0) ? ddiff * (rho_i - rho_j) * g : 0.0;

      for (int k = 0; k < DIM; k++) {
        fi[k] += F[k];
        bi[k] += sb * d[k];
      }
      // a boundary atom's DRHO slot holds its lever torque (see scatter);
      // fluid-fluid pairs, the most, skip it (a branch: measured faster
      // than selecting by arithmetic)
      const int fluid_j = aj[L::VOL] > 0.0;
      double dri_add, drj_add;
      if (!CONT) {    // staged: only the lever torque of boundary atoms
        const double tq = (DIM == 2 && !(fluid_i && fluid_j)) ? -0.5 * (d[0] * F[1] - d[1] * F[0]) : 0.0;
        dri_add = fluid_i ? 0.0 : tq;
        drj_add = fluid_j ? 0.0 : tq;
      } else if (fluid_i && fluid_j) {
        dri_add = vol_j * (rho_i * vce + dd);
        drj_add = vol_i * (rho_j * vce - dd);
      } else {
        const double tq = DIM == 2 ? -0.5 * (d[0] * F[1] - d[1] * F[0]) : 0.0;
        dri_add = fluid_i ? vol_j * (rho_i * vce + dd) : tq;
        drj_add = fluid_j ? vol_i * (rho_j * vce - dd) : tq;
      }
      dri += dri_add;
      if (NEWTON || j < nlocal) {
        double *accj = acc + (bigint) j * L::ASIZE;
        for (int k = 0; k < DIM; k++) {
          accj[L::F + k] -= F[k];
          accj[L::FB + k] -= sb * d[k];
        }
        accj[L::DRHO] += drj_add;
      }
      if (evflag)
        ev_tally_xyz(i, j, nlocal, NEWTON, 0.0, 0.0, F[0], F[1], DIM == 3 ? F[DIM - 1] : 0.0, d[0],
                     d[1], DIM == 3 ? d[DIM - 1] : 0.0);
    }
    double *acci = acc + (bigint) i * L::ASIZE;
    for (int k = 0; k < DIM; k++) {
      acci[L::F + k] += fi[k];
      acci[L::FB + k] += bi[k];
    }
    acci[L::DRHO] += dri;
    pair_at += jnum;
  }
}

/* ----------------------------------------------------------------------
   body-wall contact (METHOD 4.1), a pass of its own over the few boundary
   atoms so that the main loop stays as lean as before: pairs of one atom of
   a body near a wall (bits in bodies) and one of a wall that body can touch
   (its SPHContact's walls; all in walls) interact as if both were fluid, with
   their (extrapolated) pressures and their actual velocities; no continuity
   or transport terms (their density is the boundary fixes' business)
------------------------------------------------------------------------- */

template <class K, int NEWTON, int DIM>
void PairSPHTVF::eval_contact(int nlocal, int bodies, int walls, int on_clusters)
{
  // after the cluster force loop the fdotr virial is not summed from the
  // forces: this pass adds the virial of its pairs itself (as ev_tally)
  const int vtally = on_clusters && vflag_fdotr;
  using L = Layout<DIM>;
  int *type = atom->type, *mask = atom->mask;
  const int either = bodies | walls;
  const double cutsq_g = cut_global * cut_global;
  const double hinv = 1.0 / kernel.h, dnorm = kernel.dnorm;
  const PairList &pl = pairs();
  const int inum = pl.inum;
  int *ilist = pl.ilist, *numneigh = pl.numneigh;
  int **firstneigh = pl.firstneigh;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    if (!(mask[i] & either)) continue;
    const int ibody = mask[i] & bodies;
    const double *ai = adata + (bigint) i * L::SIZE;
    const double rho_i = ai[L::RHO], p_i = ai[L::P], vol_i = fabs(ai[L::VOL]);
    const int *jlist = firstneigh[i];
    for (int jj = 0; jj < numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      if (!(ibody ? (mask[j] & walls) : (mask[j] & bodies))) continue;
      const double *aj = adata + (bigint) j * L::SIZE;
      double d[DIM], rsq = 0.0;
      for (int k = 0; k < DIM; k++) {
        d[k] = ai[L::X + k] - aj[L::X + k];
        rsq += d[k] * d[k];
      }
      if (rsq >= cutsq_g) continue;
      // the body's own state: a pair counts only with a wall of that body
      const int bodybits = ibody ? ibody : (mask[j] & bodies);
      SPHContact *c = nullptr;
      for (auto st : contact_states)
        if ((bodybits & st->body) && st->active()) c = st;
      if (!c || !((ibody ? mask[j] : mask[i]) & c->walls)) continue;
      const double r = sqrt(rsq);
      const double g = dnorm * K::deriv(r * hinv) / r;
      const double rho_j = aj[L::RHO], vol_j = fabs(aj[L::VOL]);
      const double s = (vol_i * vol_i + vol_j * vol_j) * g;
      const double pij = (rho_j * p_i + rho_i * aj[L::P]) / (rho_i + rho_j);
      const double eta_ij = eta[type[i]][type[j]];
      double F[DIM];
      for (int k = 0; k < DIM; k++)
        F[k] = s * (-pij * d[k] + eta_ij * (ai[L::VCONT + k] - aj[L::VCONT + k]));
      const double tq = DIM == 2 ? -0.5 * (d[0] * F[1] - d[1] * F[0]) : 0.0;
      double *acci = acc + (bigint) i * L::ASIZE;
      for (int k = 0; k < DIM; k++) acci[L::F + k] += F[k];
      acci[L::DRHO] += tq;
      if (NEWTON || j < nlocal) {
        double *accj = acc + (bigint) j * L::ASIZE;
        for (int k = 0; k < DIM; k++) accj[L::F + k] -= F[k];
        accj[L::DRHO] += tq;
      }
      if (evflag)
        ev_tally_xyz(i, j, nlocal, NEWTON, 0.0, 0.0, F[0], F[1], DIM == 3 ? F[DIM - 1] : 0.0, d[0],
                     d[1], DIM == 3 ? d[DIM - 1] : 0.0);
      if (vtally) {
        const double wv = (NEWTON || j < nlocal) ? 1.0 : 0.5;
        virial[0] += wv * d[0] * F[0];
        virial[1] += wv * d[1] * F[1];
        virial[3] += wv * d[0] * F[1];
        if (DIM == 3) {
          virial[2] += wv * d[DIM - 1] * F[DIM - 1];
          virial[4] += wv * d[0] * F[DIM - 1];
          virial[5] += wv * d[1] * F[DIM - 1];
        }
      }
      c->pairs++;
    }
  }
}

/* ---------------------------------------------------------------------- */

void PairSPHTVF::density_summation()
{
  if (atom->nmax > nmax) grow(atom->nmax);
  // one mass for every type: the vector loops take it as a constant
  const double *mass = atom->mass;
  double mass_all = mass[1];
  for (int t = 2; t <= atom->ntypes; t++)
    if (mass[t] != mass_all) mass_all = -1.0;
  if (!(mass_all >= 0.0)) mass_all = -1.0;
  if (simd_variant != SPHSimd::SCALAR && mass_all >= 0.0 && use_clusters()) {
    // the cluster layout: each owned atom's sum complete on this rank, and
    // dW/dr / r left for the force loop of this step
    const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
    if (domain->dimension == 2) gather_continuity<2>(nall, 0);
    else gather_continuity<3>(nall, 0);
    double w0, dw;
    switch (kernel.type) {
      case SPHKernel::QUINTIC: SPHKernel::Quintic::eval(0.0, w0, dw); break;
      case SPHKernel::WENDLAND_C2: SPHKernel::WendlandC2::eval(0.0, w0, dw); break;
      default: SPHKernel::WendlandC4::eval(0.0, w0, dw);
    }
    for (int i = 0; i < nlocal; i++) rhosum[i] = mass_all * w0;
    SPHSimd::Args args;
    args.mass_all = mass_all;
    cluster_sums(args, 1);
    const int *mask = atom->mask;
    const int fluidbit = fix_tvf->groupbit;
    double *rho = atom->rho;
    for (int i = 0; i < nlocal; i++)
      if (mask[i] & fluidbit) rho[i] = kernel.wnorm * rhosum[i];
    gcache_valid = 0;
    return;
  }
  if (simd_variant != SPHSimd::SCALAR) {
    // vectorised (bit-identical to eval_density with simd/sum ordered); it
    // leaves the force loop of this step the packed pairs, as continuity() does
    const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
    if (domain->dimension == 2) gather_continuity<2>(nall, 1);
    else gather_continuity<3>(nall, 1);
    double w0, dw;
    switch (kernel.type) {
      case SPHKernel::QUINTIC: SPHKernel::Quintic::eval(0.0, w0, dw); break;
      case SPHKernel::WENDLAND_C2: SPHKernel::WendlandC2::eval(0.0, w0, dw); break;
      default: SPHKernel::WendlandC4::eval(0.0, w0, dw);
    }
    const int *type = atom->type;
    for (int i = 0; i < nlocal; i++) rhosum[i] = mass[type[i]] * w0;
    SPHSimd::Args args;
    simd_args(args);
    args.mass = mass;
    args.mass_all = mass_all;
    SPHSimd::density(simd_variant, args);
    finish_density();
    gcache_valid = 1;
    gcache_step = update->ntimestep;
    gcache_build = neighbor->ncalls;
    gcache_prune = prune_count;
    return;
  }
  switch (kernel.type) {
    case SPHKernel::QUINTIC: eval_density<SPHKernel::Quintic>(); break;
    case SPHKernel::WENDLAND_C2: eval_density<SPHKernel::WendlandC2>(); break;
    default: eval_density<SPHKernel::WendlandC4>();
  }
}

// the sums of the ghosts to their owners (newton), then rho of the fluid
void PairSPHTVF::finish_density()
{
  if (force->newton_pair) {
    comm_mode = 1;
    comm_reverse = 1;
    SPHSlipCompat::reverse_comm(comm, this);
    comm_reverse = 3;
  }
  double *rho = atom->rho;
  const int *mask = atom->mask;
  const int fluidbit = fix_tvf->groupbit;
  for (int i = 0; i < atom->nlocal; i++)
    if (mask[i] & fluidbit) rho[i] = kernel.wnorm * rhosum[i];
}

template <class K> void PairSPHTVF::eval_density()
{
  double **x = atom->x;
  double *mass = atom->mass;
  int *type = atom->type;
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const int newton = force->newton_pair;
  const double cutsq_g = cut_global * cut_global, hinv = 1.0 / kernel.h;
  double w0, dw;
  K::eval(0.0, w0, dw);
  for (int i = 0; i < nall; i++) rhosum[i] = (i < nlocal) ? mass[type[i]] * w0 : 0.0;

  const PairList &pl = pairs();
  const int inum = pl.inum;
  int *ilist = pl.ilist, *numneigh = pl.numneigh;
  int **firstneigh = pl.firstneigh;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double xi = x[i][0], yi = x[i][1], zi = x[i][2], mi = mass[type[i]];
    double sum = 0.0;
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double dx = xi - x[j][0], dy = yi - x[j][1], dz = zi - x[j][2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      if (rsq >= cutsq_g) continue;
      double w;
      K::eval(sqrt(rsq) * hinv, w, dw);
      sum += mass[type[j]] * w;
      if (newton || j < nlocal) rhosum[j] += mi * w;
    }
    rhosum[i] += sum;
  }
  finish_density();
}

/* ----------------------------------------------------------------------
   continuity pass: drho_i/dt = rho_i sum_j (m_j/rho_j) v_ij . grad_i W_ij
   (+ delta-SPH density diffusion 2 delta h c (rho_i - rho_j) / r dW/dr
   m_j/rho_j) of the fluid atoms, over fluid and boundary neighbours, with
   the current x, v and rho of owned and ghost atoms, into atom->drho.
   Boundary atoms get nothing: their density comes from fix sph/slip.
   Called by fix sph/tvf's pre_force after the drift, with v = v^{n+1/2}.
------------------------------------------------------------------------- */

void PairSPHTVF::continuity()
{
  if (atom->nmax > nmax) grow(atom->nmax);
  const int newton = force->newton_pair, dim = domain->dimension;
  const int nall = atom->nlocal + atom->nghost;
  const int clustered = simd_variant != SPHSimd::SCALAR && use_clusters();
  if (dim == 2) gather_continuity<2>(nall, !clustered);
  else gather_continuity<3>(nall, !clustered);
  int on_clusters = 0;
  if (clustered) {
    SPHSimd::Args args;
    cluster_sums(args, 0);
    on_clusters = 1;
  } else if (simd_variant != SPHSimd::SCALAR) {
    // vectorised (bit-identical to eval_continuity)
    SPHSimd::Args args;
    simd_args(args);
    SPHSimd::continuity(simd_variant, args);
  } else {
#define SPH_TVF_CONT(K)                                                            \
  if (dim == 2) newton ? eval_continuity<K, 1, 2>() : eval_continuity<K, 0, 2>(); \
  else newton ? eval_continuity<K, 1, 3>() : eval_continuity<K, 0, 3>();
  switch (kernel.type) {
    case SPHKernel::QUINTIC: SPH_TVF_CONT(SPHKernel::Quintic); break;
    case SPHKernel::WENDLAND_C2: SPH_TVF_CONT(SPHKernel::WendlandC2); break;
    default: SPH_TVF_CONT(SPHKernel::WendlandC4);
  }
#undef SPH_TVF_CONT
  }
  if (newton && !on_clusters) {
    comm_mode = 1;
    comm_reverse = 1;
    SPHSlipCompat::reverse_comm(comm, this);
    comm_reverse = 3;
  }
  double *drho = atom->drho;
  int *mask = atom->mask;
  const int fluidbit = fix_tvf->groupbit;
  for (int i = 0; i < atom->nlocal; i++) drho[i] = (mask[i] & fluidbit) ? rhosum[i] : 0.0;
  // for this step's compute(): nothing moves in between (same step, same list)
  cl_g_valid = on_clusters;    // (cluster_sums set its step)
  gcache_valid = !on_clusters;
  gcache_step = update->ntimestep;
  gcache_build = neighbor->ncalls;
  gcache_prune = prune_count;
}

// a compact record per atom (x, v, rho, signed volume: > 0 fluid) in the
// adata buffer, which compute() refills after this pass: the loop reads one
// contiguous record per neighbour instead of five atom arrays; and room for
// dW/dr / r of every list entry
template <int DIM> void PairSPHTVF::gather_continuity(int nall, int records)
{
  using C = CLayout<DIM>;
  static_assert(C::SIZE <= Layout<DIM>::SIZE, "continuity record fits in adata");
  double **x = atom->x, **v = atom->v;
  double *rho = atom->rho, *mass = atom->mass;
  int *type = atom->type, *mask = atom->mask;
  const int fluidbit = fix_tvf->groupbit;
  if (records) {
    for (int i = 0; i < nall; i++) {
      double *a = adata + (bigint) i * C::SIZE;
      for (int k = 0; k < DIM; k++) a[C::X + k] = x[i][k], a[C::V + k] = v[i][k];
      a[C::RHO] = rho[i];
      const double vol = mass[type[i]] / fabs(rho[i]);    // sign = role (group), as in gather()
      a[C::VOL] = (mask[i] & fluidbit) ? vol : -vol;
      rhosum[i] = 0.0;
    }
    pad_record<DIM, C>(nall);
  } else
    for (int i = 0; i < atom->nlocal; i++) rhosum[i] = 0.0;    // the cluster passes add to owned atoms only

  const PairList &pl = pairs();
  const int inum = pl.inum;
  const bigint npairs = listed_pairs(inum, pl.ilist, pl.numneigh);
  if (npairs > gcache_max) {
    gcache_max = npairs + npairs / 8;
    memory->destroy(gcache);
    // the vectorised pass writes whole vectors: up to PAD doubles past the end
    memory->create(gcache, gcache_max + SPHSimd::PAD, "sph/tvf:gcache");
  }
  if (simd_variant != SPHSimd::SCALAR) {
    if (simd_cmax < gcache_max) {
      simd_cmax = gcache_max;
      memory->destroy(simd_cj);
      memory->destroy(simd_cg);
      memory->create(simd_cj, simd_cmax + SPHSimd::PAD, "sph/tvf:simd_cj");
      memory->create(simd_cg, simd_cmax + SPHSimd::PAD, "sph/tvf:simd_cg");
    }
    if (simd_cnum_max < inum) {
      simd_cnum_max = inum;
      memory->destroy(simd_cnum);
      memory->create(simd_cnum, simd_cnum_max, "sph/tvf:simd_cnum");
    }
  }
}

template <class K, int NEWTON, int DIM> void PairSPHTVF::eval_continuity()
{
  using C = CLayout<DIM>;
  constexpr int X = C::X, V = C::V, RHO = C::RHO, VOL = C::VOL, SIZE = C::SIZE;
  const int nlocal = atom->nlocal;
  const double cutsq_g = cut_global * cut_global;
  const double hinv = 1.0 / kernel.h, dnorm = kernel.dnorm;
  const double ddiff = 2.0 * delta * kernel.h * eos.c;
  const PairList &pl = pairs();
  const int inum = pl.inum;
  int *ilist = pl.ilist, *numneigh = pl.numneigh;
  int **firstneigh = pl.firstneigh;
  double *gc = gcache;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const double *ai = adata + (bigint) i * SIZE;
    const int fluid_i = ai[VOL] > 0.0;
    const double rho_i = ai[RHO], vol_i = fabs(ai[VOL]);
    double dri = 0.0;
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double *aj = adata + (bigint) j * SIZE;
      const int fluid_j = aj[VOL] > 0.0;
      gc[jj] = 0.0;    // the force loop skips boundary-boundary pairs too
      if (!fluid_i && !fluid_j) continue;
      double d[DIM], rsq = 0.0;
      for (int k = 0; k < DIM; k++) {
        d[k] = ai[X + k] - aj[X + k];
        rsq += d[k] * d[k];
      }
      if (rsq >= cutsq_g) continue;
      const double r = sqrt(rsq);
      const double g = dnorm * K::deriv(r * hinv) / r;
      gc[jj] = g;
      const double rho_j = aj[RHO], vol_j = fabs(aj[VOL]);
      double vce = 0.0;
      for (int k = 0; k < DIM; k++) vce += (ai[V + k] - aj[V + k]) * d[k];
      vce *= g;
      // delta-SPH density diffusion: delta h c laplacian(rho)
      const double dd = ddiff != 0.0 ? ddiff * (rho_i - rho_j) * g : 0.0;
      if (fluid_i) dri += vol_j * (rho_i * vce + dd);
      if (fluid_j && (NEWTON || j < nlocal)) rhosum[j] += vol_i * (rho_j * vce - dd);
    }
    rhosum[i] += dri;
    gc += jnum;
  }
}

/* ---------------------------------------------------------------------- */

int PairSPHTVF::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  const int last = first + n;
  if (comm_mode == 0) {    // 3 values: bgforce x, y and z (3D) or the lever torque (2D)
    const int dim3 = domain->dimension == 3;
    for (int i = first; i < last; i++) {
      buf[m++] = bgforce[i][0];
      buf[m++] = bgforce[i][1];
      buf[m++] = dim3 ? bgforce[i][2] : lever[i];
    }
  } else {
    for (int i = first; i < last; i++) buf[m++] = rhosum[i];
  }
  return m;
}

void PairSPHTVF::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  if (comm_mode == 0) {
    const int dim3 = domain->dimension == 3;
    for (int i = 0; i < n; i++) {
      const int j = list[i];
      bgforce[j][0] += buf[m++];
      bgforce[j][1] += buf[m++];
      (dim3 ? bgforce[j][2] : lever[j]) += buf[m++];
    }
  } else {
    for (int i = 0; i < n; i++) rhosum[list[i]] += buf[m++];
  }
}

/* ---------------------------------------------------------------------- */

void PairSPHTVF::write_restart_settings(FILE *fp)
{
  fwrite(&cut_global, sizeof(double), 1, fp);
  fwrite(&eos.rho0, sizeof(double), 1, fp);
  fwrite(&eos.c, sizeof(double), 1, fp);
  fwrite(&eos.chi, sizeof(double), 1, fp);
  fwrite(&pb, sizeof(double), 1, fp);
  fwrite(&delta, sizeof(double), 1, fp);
  fwrite(&kernel_type, sizeof(int), 1, fp);
}

void PairSPHTVF::read_restart_settings(FILE *fp)
{
  double buf[6];
  if (comm->me == 0) {
    utils::sfread(FLERR, buf, sizeof(double), 6, fp, nullptr, error);
    utils::sfread(FLERR, &kernel_type, sizeof(int), 1, fp, nullptr, error);
  }
  MPI_Bcast(buf, 6, MPI_DOUBLE, 0, world);
  MPI_Bcast(&kernel_type, 1, MPI_INT, 0, world);
  cut_global = buf[0];
  eos.rho0 = buf[1];
  eos.c = buf[2];
  eos.chi = buf[3];
  pb = buf[4];
  delta = buf[5];
}

void PairSPHTVF::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      fwrite(&setflag[i][j], sizeof(int), 1, fp);
      if (setflag[i][j]) fwrite(&eta[i][j], sizeof(double), 1, fp);
    }
}

void PairSPHTVF::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();
  const int me = comm->me;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
      if (setflag[i][j]) {
        if (me == 0) utils::sfread(FLERR, &eta[i][j], sizeof(double), 1, fp, nullptr, error);
        MPI_Bcast(&eta[i][j], 1, MPI_DOUBLE, 0, world);
      }
    }
}

/* ---------------------------------------------------------------------- */

void *PairSPHTVF::extract(const char *name, int &dim)
{
  dim = 0;
  if (strcmp(name, "cut_global") == 0) return (void *) &cut_global;
  if (strcmp(name, "pb") == 0) return (void *) &pb;
  if (strcmp(name, "prune_skin") == 0) return (void *) &prune_skin;
  if (strcmp(name, "prunes") == 0) return (void *) &prune_count;
  dim = 2;
  if (strcmp(name, "eta") == 0) return (void *) eta;
  return nullptr;
}

double PairSPHTVF::memory_usage()
{
  return (double) nmax * (Layout<3>::SIZE + Layout<3>::ASIZE + 5) * sizeof(double) +
      (double) pl_nmax * (2 * sizeof(int) + sizeof(int *) + 3 * sizeof(double)) + (double) pl_pmax * sizeof(int) +
      (double) bf_pairs.capacity() * sizeof(int) + clusters.memory_usage() + (double) cl_fluid.capacity() * sizeof(int);
}
