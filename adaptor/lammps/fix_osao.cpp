/* fix osao: see fix_osao.h. The deck text the fix hands to osao_initialize is
 *
 *   every N, output PATTERN, the fix's own defaults (log none; for 2-D runs view 0 0 up 0 1 0,
 *   as dump image), `deck FILE` if given (osao reads the file in its place), then the other
 *   fix-line arguments, joined by spaces (quoted where needed)
 *
 * so the fix line overrides the deck file, which overrides the fix's defaults. Each part is
 * named by a `#line` directive, so osao's messages say "at the fix line" or FILE:LINE:COLUMN
 * themselves. Progress lines come from osao through its log callback. */
#include "fix_osao.h"
#include "fix_deck.h"

#include "atom.h"
#include "comm.h"
#include "compute.h"
#include "domain.h"
#include "error.h"
#include "group.h"
#include "input.h"
#include "modify.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include <osao/osao.h>

#include <mpi.h>

#include <algorithm>
#include <climits>
#include <cstdio>
#include <cstdlib>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {

void warning_callback(osao_status, const char *message, void *user)
{
  static_cast<FixOSAO *>(user)->osao_warning(message ? message : "");
}

// Rank 0's progress lines from osao, printed as LAMMPS prints its own.
void log_callback(const char *line, void *user)
{
  static_cast<FixOSAO *>(user)->osao_line(line ? line : "");
}

}    // namespace

/* ---------------------------------------------------------------------- */

FixOSAO::FixOSAO(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
{
  const std::string usage = "; usage: fix ID group osao N PATTERN keyword value ...";
  if (narg < 5)
    error->all(FLERR, std::string("Illegal fix osao command: too few arguments") + usage);
  nevery = utils::inumeric(FLERR, arg[3], false, lmp);
  if (nevery <= 0)
    error->all(FLERR, std::string("Illegal fix osao command: N must be a positive integer, not ") +
                          arg[3] + usage);
  pattern = arg[4];
  check_box();

  // The deck text: see fix_deck.h. Errors are collected first: error->all must not run inside
  // a try block (it may throw LAMMPS's own exception).
  std::string why, text;
  try {
    const osao_fix::FixLine line =
        osao_fix::split_fix_line(std::vector<std::string>(arg + 5, arg + narg));
    text = osao_fix::fix_deck(nevery, pattern, domain->dimension == 2, line.deck_file, line.rest)
               .text;
  } catch (const std::exception &e) {
    why = e.what();
  }
  if (!why.empty()) error->all(FLERR, "fix osao: " + why + usage);

  osao_status status = osao_initialize(nullptr, text.c_str(), MPI_Comm_c2f(world), &context);
  if (status != OSAO_OK || !context) {
    context = nullptr;
    error->all(FLERR, "fix osao: " + std::string(osao_last_error(nullptr)));
  }
  // What the fix itself needs of the settings, after the deck file and the fix line.
  pattern = osao_setting(context, "output");
  own_log = std::string(osao_setting(context, "log")) == "none";
  scalar_name = osao_setting(context, "color_by");
  resolve_scalar(false);
  // on_error warn and no GL: osao returned a context with rendering off, and the reason.
  const std::string off = osao_last_error(context);
  if (!off.empty() && comm->me == 0) error->warning(FLERR, "fix osao: " + off);
  osao_set_error_callback(context, warning_callback, this);
  if (own_log) osao_set_log_callback(context, log_callback, this);

  if (comm->me == 0 && own_log)
    utils::logmesg(lmp, "fix osao: rendering group " + std::string(group->names[igroup]) +
                            " every " + std::to_string(nevery) + " steps to " + pattern + "\n");
}

/* ---------------------------------------------------------------------- */

FixOSAO::~FixOSAO()
{
  // LAMMPS may be taking itself down: the summary was printed at post_run.
  osao_set_log_callback(context, nullptr, nullptr);
  osao_finalize(context);
}

/* ---------------------------------------------------------------------- */

int FixOSAO::setmask()
{
  return END_OF_STEP;
}

/* ---------------------------------------------------------------------- */

void FixOSAO::init()
{
  check_box();
  resolve_scalar(true);
}

void FixOSAO::check_box() const
{
  if (domain->triclinic)
    error->all(FLERR, std::string("fix osao: triclinic boxes are not supported; draw an "
                                  "orthogonal box, or use dump image for this run"));
}

/* ---------------------------------------------------------------------- */

void FixOSAO::setup(int)
{
  // A picture of the initial state (run 0 included), when the step is one that is rendered.
  if (update->ntimestep % nevery == 0) render();
  // Computes such as pe/atom only tally on steps they were told of in advance.
  if (source == Source::compute || source == Source::variable)
    modify->addstep_compute(next_render_step());
}

bigint FixOSAO::next_render_step() const
{
  return (update->ntimestep / nevery + 1) * nevery;
}

/* ----------------------------------------------------------------------
   color_by: which LAMMPS per-atom quantity. Called at the fix line (names and atom
   attributes) and at init (computes, fixes and variables can be defined after the fix).
------------------------------------------------------------------------- */

namespace {

// c_ID, c_ID[N], f_ID, f_ID[N], v_NAME: the kind ('c', 'f', 'v'), the ID and N (0 without
// [N], -1 for an N past INT_MAX). Parsed by hand: a regex recurses per character, and a long
// value would overflow the stack.
bool parse_reference(const std::string &q, char &kind, std::string &id, long long &column,
                     bool &bracket)
{
  if (q.size() < 3 || (q[0] != 'c' && q[0] != 'f' && q[0] != 'v') || q[1] != '_') return false;
  kind = q[0];
  const size_t open = q.find('[', 2);
  id = q.substr(2, open == std::string::npos ? std::string::npos : open - 2);
  bracket = open != std::string::npos;
  column = 0;
  if (id.empty()) return false;
  if (!bracket) return true;
  if (q.back() != ']' || open + 2 >= q.size()) return false;
  for (size_t i = open + 1; i + 1 < q.size(); ++i) {
    if (q[i] < '0' || q[i] > '9') return false;
    if (column >= 0) column = column * 10 + (q[i] - '0');
    if (column > 2147483647LL) column = -1;
  }
  return true;
}

}    // namespace

void FixOSAO::resolve_scalar(bool at_init)
{
  if (scalar_name.empty()) return;
  const std::string &q = scalar_name;
  const std::string what = "fix osao: color_by " + q + ": ";
  char kind = 0;
  long long column = 0;
  bool bracket = false;
  if (!parse_reference(q, kind, scalar_id, column, bracket)) {
    static const std::vector<std::string> attributes = {
        "x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz", "q", "mass", "radius", "id", "type"};
    if (std::find(attributes.begin(), attributes.end(), q) == attributes.end())
      error->all(FLERR, what + "not a per-atom quantity; use x y z vx vy vz fx fy fz q mass "
                               "radius id type, c_ID, c_ID[N], f_ID, f_ID[N] or v_NAME");
    if (q == "q" && !atom->q_flag) error->all(FLERR, what + "this atom style has no charge");
    if (q == "radius" && !atom->radius_flag)
      error->all(FLERR, what + "this atom style has no per-atom radius");
    source = Source::atom;
    return;
  }
  if (column < 0) error->all(FLERR, what + "no column " + q.substr(q.find('[')) + " (too large)");
  scalar_column = int(column);
  if (kind == 'v') {
    source = Source::variable;
    if (bracket) error->all(FLERR, what + "a variable takes no [N]");
    if (!at_init) return;
    scalar_index = input->variable->find(scalar_id.c_str());
    if (scalar_index < 0)
      error->all(FLERR, what + "no variable '" + scalar_id + "' (define it before the run)");
    if (!input->variable->atomstyle(scalar_index))
      error->all(FLERR, what + "variable '" + scalar_id + "' is not atom-style");
    return;
  }
  source = kind == 'c' ? Source::compute : Source::fix;
  if (!at_init) return;
  const std::string noun = kind == 'c' ? "compute" : "fix";
  scalar_index = kind == 'c' ? modify->find_compute(scalar_id) : modify->find_fix(scalar_id);
  if (scalar_index < 0)
    error->all(FLERR, what + "no " + noun + " '" + scalar_id + "' (define it before the run)");
  int peratom = 0, columns = 0;
  if (kind == 'c') {
    const Compute *c = modify->compute[scalar_index];
    peratom = c->peratom_flag, columns = c->size_peratom_cols;
  } else {
    const Fix *f = modify->fix[scalar_index];
    peratom = f->peratom_flag, columns = f->size_peratom_cols;
    if (peratom && nevery % f->peratom_freq != 0)
      error->all(FLERR, what + "fix " + scalar_id + " has per-atom values every " +
                            std::to_string(f->peratom_freq) +
                            " steps; render at a multiple of that");
  }
  if (!peratom) error->all(FLERR, what + noun + " " + scalar_id + " has no per-atom values");
  if (scalar_column == 0 && columns > 0)
    error->all(FLERR, what + noun + " " + scalar_id + " has " + std::to_string(columns) +
                          " per-atom columns; pick one with [N]");
  if (scalar_column > 0 && (columns == 0 || scalar_column > columns))
    error->all(FLERR, what + noun + " " + scalar_id + " has " +
                          (columns ? std::to_string(columns) + " per-atom columns"
                                   : std::string("a per-atom vector, not columns")) +
                          "; no column " + std::to_string(scalar_column));
}

// nullptr when there is none.
const double *FixOSAO::scalar_values(size_t &stride)
{
  const int nlocal = atom->nlocal;
  stride = sizeof(double);
  if (source == Source::none || nlocal == 0) return nullptr;
  const std::string &q = scalar_name;
  if (source == Source::atom) {
    // Positions, velocities and forces: one component of the xyz rows, zero-copy.
    const size_t vec3 = 3 * sizeof(double);
    if (q == "x" || q == "y" || q == "z") return stride = vec3, &atom->x[0][q[0] - 'x'];
    if (q == "vx" || q == "vy" || q == "vz") return stride = vec3, &atom->v[0][q[1] - 'x'];
    if (q == "fx" || q == "fy" || q == "fz") return stride = vec3, &atom->f[0][q[1] - 'x'];
    if (q == "q") return atom->q;
    if (q == "radius") return atom->radius;
    if (q == "mass" && atom->rmass_flag) return atom->rmass;
    scalar_copy.resize(size_t(nlocal));
    for (int i = 0; i < nlocal; ++i)
      scalar_copy[i] = q == "mass" ? atom->mass[atom->type[i]]
                       : q == "id" ? double(atom->tag[i])
                                   : double(atom->type[i]);
    return scalar_copy.data();
  }
  if (source == Source::variable) {
    modify->clearstep_compute();
    scalar_copy.resize(size_t(nlocal));
    input->variable->compute_atom(scalar_index, igroup, scalar_copy.data(), 1, 0);
    modify->addstep_compute(next_render_step());
    return scalar_copy.data();
  }
  double *vector = nullptr, **array = nullptr;
  int columns = 0;
  if (source == Source::compute) {
    modify->clearstep_compute();
    Compute *c = modify->compute[scalar_index];
    if (!(c->invoked_flag & Compute::INVOKED_PERATOM)) {
      c->compute_peratom();
      c->invoked_flag |= Compute::INVOKED_PERATOM;
    }
    modify->addstep_compute(next_render_step());
    vector = c->vector_atom, array = c->array_atom, columns = c->size_peratom_cols;
  } else {
    const Fix *f = modify->fix[scalar_index];
    vector = f->vector_atom, array = f->array_atom, columns = f->size_peratom_cols;
  }
  if (scalar_column == 0) return vector;
  // LAMMPS allocates per-atom arrays as one block, rows after each other.
  stride = size_t(columns) * sizeof(double);
  return array ? &array[0][scalar_column - 1] : nullptr;
}

void FixOSAO::end_of_step()
{
  render();
}

/* ---------------------------------------------------------------------- */

void FixOSAO::render()
{
  const bigint step = update->ntimestep;
  if (!context || step == last_rendered) return;
  last_rendered = step;

  const int nlocal = atom->nlocal;
  osao_particles p{};
  p.count = size_t(nlocal);
  p.real = OSAO_FLOAT64;
  double *x = nlocal > 0 ? &atom->x[0][0] : nullptr;
  p.x = x;
  p.y = x ? x + 1 : nullptr;
  p.z = x ? x + 2 : nullptr;
  p.position_stride = 3 * sizeof(double);
  static_assert(sizeof(int) == sizeof(int32_t), "LAMMPS atom types are int32");
  p.type = reinterpret_cast<const int32_t *>(atom->type);
  p.type_stride = sizeof(int);
  if (atom->radius_flag && atom->radius) {
    p.radius = atom->radius;
    p.radius_stride = sizeof(double);
  }
  p.scalar = scalar_values(p.scalar_stride);
  if (igroup != 0) {    // group "all" draws every owned atom: no mask
    group_mask.resize(size_t(nlocal));
    const int *mask = atom->mask;
    for (int i = 0; i < nlocal; ++i) group_mask[i] = (mask[i] & groupbit) ? 1 : 0;
    p.mask = group_mask.data();
    p.mask_stride = 1;
  }
  osao_box box{};
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = domain->boxlo[a];
    box.hi[a] = domain->boxhi[a];
    box.periodic[a] = domain->periodicity[a];
  }
  if (domain->dimension == 2) {
    // A 2-D run: the atoms lie in z = 0 and LAMMPS's z extent (periodic, a fraction of an
    // atom thick) means nothing. A flat box gives osao a flat density volume, one voxel as
    // thick as it is wide; a thin periodic slab would wrap the neighbours into each voxel.
    box.lo[2] = box.hi[2] = 0.5 * (domain->boxlo[2] + domain->boxhi[2]);
    box.periodic[2] = 0;
  }
  const double time = update->atime + double(step - update->atimestep) * update->dt;

  const osao_status status = osao_execute(context, step, time, &p, &box);
  if (status != OSAO_OK && status != OSAO_SKIPPED)    // only with `on_error abort`
    error->all(FLERR, "fix osao: step " + std::to_string(step) + ": " + osao_last_error(context));
}

/* ---------------------------------------------------------------------- */

void FixOSAO::post_run()
{
  // The frames written behind the run are in place, and said, before its summary.
  const osao_status flushed = osao_flush(context);
  if (flushed != OSAO_OK && flushed != OSAO_SKIPPED)    // only with `on_error abort`
    error->all(FLERR, "fix osao: " + std::string(osao_last_error(context)));
  osao_frame_report report{};
  if (comm->me != 0 || !own_log || osao_last_report(context, &report) != OSAO_OK) return;
  char line[256];
  std::snprintf(line, sizeof line,
                "fix osao: %lld frames written, %lld failed, %.2f s in osao so far\n",
                report.frames, report.failures, report.seconds);
  utils::logmesg(lmp, std::string(line));
}

/* ---------------------------------------------------------------------- */

void FixOSAO::osao_warning(const std::string &message)
{
  if (comm->me == 0) error->warning(FLERR, "fix osao: " + message);
}

void FixOSAO::osao_line(const std::string &line)
{
  utils::logmesg(lmp, "fix osao: " + line + "\n");
}
