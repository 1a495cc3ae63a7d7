/* ----------------------------------------------------------------------
   SPH_SLIP package for LAMMPS: pair style sph/tvf
   See doc/pair_sph_tvf.rst and METHOD section 2.
------------------------------------------------------------------------- */

#include "pair_sph_tvf.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_sph_tvf.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "sph_slip_compat.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

PairSPHTVF::PairSPHTVF(LAMMPS *lmp) :
    Pair(lmp), bgforce(nullptr), eta(nullptr), nmax(0), rhosum(nullptr), comm_mode(0),
    fix_tvf(nullptr), adata(nullptr)
{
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
  memory->destroy(rhosum);
  memory->sfree(adata);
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
  memory->destroy(rhosum);
  memory->create(bgforce, nmax, 3, "sph/tvf:bgforce");
  memory->create(rhosum, nmax, "sph/tvf:rhosum");
  memory->sfree(adata);
  adata = (AtomData *) memory->smalloc(sizeof(AtomData) * nmax, "sph/tvf:adata");
}

/* ----------------------------------------------------------------------
   pair_style sph/tvf cutoff c value [rho0 value] [pb value] [chi value]
                      [kernel quintic|wendland/c2|wendland/c4]
------------------------------------------------------------------------- */

void PairSPHTVF::settings(int narg, char **arg)
{
  if (narg < 1) error->all(FLERR, "Illegal pair_style sph/tvf command: expected a cutoff");
  cut_global = utils::numeric(FLERR, arg[0], false, lmp);
  if (cut_global <= 0.0) error->all(FLERR, "Pair style sph/tvf: cutoff {} must be > 0", arg[0]);
  eos.rho0 = 1.0;
  eos.c = -1.0;
  eos.chi = 0.0;
  pb = -1.0;
  delta = 0.0;
  kernel_type = SPHKernel::QUINTIC;

  int iarg = 1;
  while (iarg < narg) {
    if (iarg + 2 > narg)
      error->all(FLERR, "Illegal pair_style sph/tvf command: keyword {} needs a value", arg[iarg]);
    const char *key = arg[iarg], *val = arg[iarg + 1];
    if (strcmp(key, "c") == 0) {
      eos.c = utils::numeric(FLERR, val, false, lmp);
      if (eos.c <= 0.0) error->all(FLERR, "Pair style sph/tvf: sound speed c {} must be > 0", val);
    } else if (strcmp(key, "rho0") == 0) {
      eos.rho0 = utils::numeric(FLERR, val, false, lmp);
      if (eos.rho0 <= 0.0) error->all(FLERR, "Pair style sph/tvf: rho0 {} must be > 0", val);
    } else if (strcmp(key, "pb") == 0) {
      pb = utils::numeric(FLERR, val, false, lmp);
      if (pb < 0.0) error->all(FLERR, "Pair style sph/tvf: background pressure pb {} must be >= 0", val);
    } else if (strcmp(key, "chi") == 0) {
      eos.chi = utils::numeric(FLERR, val, false, lmp);
    } else if (strcmp(key, "delta") == 0) {
      delta = utils::numeric(FLERR, val, false, lmp);
      if (delta < 0.0) error->all(FLERR, "Pair style sph/tvf: density diffusion delta {} must be >= 0", val);
    } else if (strcmp(key, "kernel") == 0) {
      kernel_type = SPHKernel::parse(val);
      if (kernel_type < 0)
        error->all(FLERR,
                   "Pair style sph/tvf: unknown kernel {} (quintic, wendland/c2, wendland/c4)", val);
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
  const double eta_one = utils::numeric(FLERR, arg[2], false, lmp);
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

  fix_tvf = nullptr;
  int nfound = 0;
  for (int i = 0; i < modify->nfix; i++)
    if (strcmp(modify->fix[i]->style, "sph/tvf") == 0) {
      fix_tvf = dynamic_cast<FixSPHTVF *>(modify->fix[i]);
      nfound++;
    }
  if (nfound == 0)
    error->all(FLERR, "Pair style sph/tvf requires fix sph/tvf (it defines the fluid group)");
  if (nfound > 1) error->all(FLERR, "Pair style sph/tvf allows only one fix sph/tvf");

  kernel.set(kernel_type, domain->dimension, cut_global);
  SPHSlipCompat::request_pair_half(neighbor, this, instance_me);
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

  // per-atom work once per atom, not per pair
  double **x = atom->x, **v = atom->v, **vaux = fix_tvf->vaux;
  double *rho = atom->rho, *mass = atom->mass;
  int *type = atom->type, *mask = atom->mask;
  const int fluidbit = fix_tvf->groupbit;
  const int transport = fix_tvf->transport;
  for (int i = 0; i < nall; i++) {
    AtomData &a = adata[i];
    a.fluid = (mask[i] & fluidbit) ? 1 : 0;
    a.rho = rho[i];
    a.p = eos.pressure(rho[i]);
    a.vol = mass[type[i]] / rho[i];
    a.volsq = a.vol * a.vol;
    for (int k = 0; k < 3; k++) {
      a.x[k] = x[i][k];
      a.vcont[k] = v[i][k];
      if (a.fluid) {
        a.vvisc[k] = v[i][k];
        a.rv[k] = rho[i] * v[i][k];
        a.dvt[k] = transport ? vaux[i][k] - v[i][k] : 0.0;
      } else {
        a.vvisc[k] = vaux[i][k];
        a.rv[k] = a.dvt[k] = 0.0;
      }
    }
    bgforce[i][0] = bgforce[i][1] = bgforce[i][2] = 0.0;
  }

  const int newton = force->newton_pair;
  switch (kernel.type) {
    case SPHKernel::QUINTIC:
      newton ? eval<SPHKernel::Quintic, 1>(nlocal, nall) : eval<SPHKernel::Quintic, 0>(nlocal, nall);
      break;
    case SPHKernel::WENDLAND_C2:
      newton ? eval<SPHKernel::WendlandC2, 1>(nlocal, nall)
             : eval<SPHKernel::WendlandC2, 0>(nlocal, nall);
      break;
    default:
      newton ? eval<SPHKernel::WendlandC4, 1>(nlocal, nall)
             : eval<SPHKernel::WendlandC4, 0>(nlocal, nall);
  }

  if (newton) {
    comm_mode = 0;
    comm_reverse = 3;
    SPHSlipCompat::reverse_comm(comm, this);
  }
  if (vflag_fdotr) virial_fdotr_compute();
}

/* ----------------------------------------------------------------------
   the pair loop: momentum (pressure, viscous, A-term), continuity,
   background-pressure force. F_ij = -F_ji for every term, so momentum is
   conserved pairwise.
------------------------------------------------------------------------- */

template <class K, int NEWTON> void PairSPHTVF::eval(int nlocal, int /*nall*/)
{
  double **f = atom->f;
  double *drho = atom->drho;
  int *type = atom->type;
  const double cutsq_g = cut_global * cut_global;
  const double hinv = 1.0 / kernel.h, dnorm = kernel.dnorm;
  const double pbg = pb;
  const double ddiff = 2.0 * delta * kernel.h * eos.c;

  const int inum = list->inum;
  int *ilist = list->ilist, *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const AtomData &ai = adata[i];
    const int itype = type[i];
    const double *etai = eta[itype];
    double fx = 0.0, fy = 0.0, fz = 0.0, dr = 0.0, bx = 0.0, by = 0.0, bz = 0.0;
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];

    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const AtomData &aj = adata[j];
      if (!(ai.fluid | aj.fluid)) continue;    // boundary-boundary: no interaction
      const double dx = ai.x[0] - aj.x[0], dy = ai.x[1] - aj.x[1], dz = ai.x[2] - aj.x[2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      if (rsq >= cutsq_g) continue;

      const double r = sqrt(rsq), rinv = 1.0 / r;
      double w, dw;
      K::eval(r * hinv, w, dw);
      const double dWdr = dnorm * dw;
      const double ex = dx * rinv, ey = dy * rinv, ez = dz * rinv;

      const double s = (ai.volsq + aj.volsq) * dWdr;
      const double pij = (aj.rho * ai.p + ai.rho * aj.p) / (ai.rho + aj.rho);
      const double visc = etai[type[j]] * rinv;
      const double dti = ai.dvt[0] * ex + ai.dvt[1] * ey + ai.dvt[2] * ez;
      const double dtj = aj.dvt[0] * ex + aj.dvt[1] * ey + aj.dvt[2] * ez;
      const double Fx = s * (-pij * ex + visc * (ai.vvisc[0] - aj.vvisc[0]) +
                             0.5 * (ai.rv[0] * dti + aj.rv[0] * dtj));
      const double Fy = s * (-pij * ey + visc * (ai.vvisc[1] - aj.vvisc[1]) +
                             0.5 * (ai.rv[1] * dti + aj.rv[1] * dtj));
      const double Fz = s * (-pij * ez + visc * (ai.vvisc[2] - aj.vvisc[2]) +
                             0.5 * (ai.rv[2] * dti + aj.rv[2] * dtj));
      const double vce = ((ai.vcont[0] - aj.vcont[0]) * ex + (ai.vcont[1] - aj.vcont[1]) * ey +
                          (ai.vcont[2] - aj.vcont[2]) * ez) * dWdr;
      const double sb = -pbg * s;
      // delta-SPH density diffusion: delta h c laplacian(rho)
      const double dd = ddiff * (ai.rho - aj.rho) * dWdr * rinv;

      fx += Fx;
      fy += Fy;
      fz += Fz;
      dr += aj.vol * (ai.rho * vce + dd);
      bx += sb * ex;
      by += sb * ey;
      bz += sb * ez;
      if (NEWTON || j < nlocal) {
        f[j][0] -= Fx;
        f[j][1] -= Fy;
        f[j][2] -= Fz;
        drho[j] += ai.vol * (aj.rho * vce - dd);
        bgforce[j][0] -= sb * ex;
        bgforce[j][1] -= sb * ey;
        bgforce[j][2] -= sb * ez;
      }
      if (evflag) ev_tally_xyz(i, j, nlocal, NEWTON, 0.0, 0.0, Fx, Fy, Fz, dx, dy, dz);
    }
    f[i][0] += fx;
    f[i][1] += fy;
    f[i][2] += fz;
    drho[i] += dr;
    bgforce[i][0] += bx;
    bgforce[i][1] += by;
    bgforce[i][2] += bz;
  }
}

/* ---------------------------------------------------------------------- */

void PairSPHTVF::density_summation()
{
  if (atom->nmax > nmax) grow(atom->nmax);
  switch (kernel.type) {
    case SPHKernel::QUINTIC: eval_density<SPHKernel::Quintic>(); break;
    case SPHKernel::WENDLAND_C2: eval_density<SPHKernel::WendlandC2>(); break;
    default: eval_density<SPHKernel::WendlandC4>();
  }
}

template <class K> void PairSPHTVF::eval_density()
{
  double **x = atom->x;
  double *rho = atom->rho, *mass = atom->mass;
  int *type = atom->type, *mask = atom->mask;
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const int newton = force->newton_pair;
  const double cutsq_g = cut_global * cut_global, hinv = 1.0 / kernel.h;
  double w0, dw;
  K::eval(0.0, w0, dw);
  for (int i = 0; i < nall; i++) rhosum[i] = (i < nlocal) ? mass[type[i]] * w0 : 0.0;

  const int inum = list->inum;
  int *ilist = list->ilist, *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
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
  if (newton) {
    comm_mode = 1;
    comm_reverse = 1;
    SPHSlipCompat::reverse_comm(comm, this);
    comm_reverse = 3;
  }
  const int fluidbit = fix_tvf->groupbit;
  for (int i = 0; i < nlocal; i++)
    if (mask[i] & fluidbit) rho[i] = kernel.wnorm * rhosum[i];
}

/* ---------------------------------------------------------------------- */

int PairSPHTVF::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  const int last = first + n;
  if (comm_mode == 0) {
    for (int i = first; i < last; i++) {
      buf[m++] = bgforce[i][0];
      buf[m++] = bgforce[i][1];
      buf[m++] = bgforce[i][2];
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
    for (int i = 0; i < n; i++) {
      const int j = list[i];
      bgforce[j][0] += buf[m++];
      bgforce[j][1] += buf[m++];
      bgforce[j][2] += buf[m++];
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
  dim = 2;
  if (strcmp(name, "eta") == 0) return (void *) eta;
  return nullptr;
}

double PairSPHTVF::memory_usage()
{
  return (double) nmax * (sizeof(AtomData) + 4 * sizeof(double));
}
