/* fix osao: see fix_osao.h. The deck text the fix hands to osao_initialize is
 *
 *   every N, output PATTERN, the fix's own defaults (log none, schedule caller; for 2-D runs
 *   view 0 0 up 0 1 0 as dump image, and zoom box), `deck FILE` if given (osao reads the file in
 *   its place),
 *   then the other fix-line arguments, joined by spaces (quoted where needed)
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
#include "universe.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include <osao/osao.h>

#include <mpi.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>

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
  if (narg < 5) error->all(FLERR, prefix() + "too few arguments" + usage);
  nevery = utils::inumeric(FLERR, arg[3], false, lmp);
  if (nevery <= 0)
    error->all(FLERR, prefix() + "N must be a positive integer, not " + arg[3] + usage);
  pattern = arg[4];

  // The deck text: see fix_deck.h. Errors are collected first: error->all must not run inside
  // a try block (it may throw LAMMPS's own exception).
  std::string why, text;
  osao_fix::FixLine line;
  try {
    line = osao_fix::split_fix_line(std::vector<std::string>(arg + 5, arg + narg));
    text = osao_fix::fix_deck(nevery, pattern, domain->dimension == 2, line.deck_file, line.rest,
                              partition())
               .text;
  } catch (const std::exception &e) {
    why = e.what();
  }
  if (!why.empty()) error->all(FLERR, prefix() + why + usage);

  osao_status status = osao_initialize(nullptr, text.c_str(), MPI_Comm_c2f(world), &context);
  if (status != OSAO_OK || !context) {
    context = nullptr;
    error->all(FLERR, prefix() + osao_last_error(nullptr));
  }
  // What the fix itself needs of the settings, after the deck file and the fix line.
  pattern = osao_setting(context, "output");
  own_log = std::string(osao_setting(context, "log")) == "none";
  scalar_name = osao_setting(context, "color_by");
  check_settings();
  resolve_scalar(false);
  check_box();
  read_type_sizes();
  // on_error warn and no GL: osao returned a context with rendering off, and the reason.
  const std::string off = osao_last_error(context);
  if (!off.empty() && comm->me == 0) error->warning(FLERR, prefix() + off);
  osao_set_error_callback(context, warning_callback, this);
  if (own_log) osao_set_log_callback(context, log_callback, this);
  say_what_is_drawn();
  if (atom->ellipsoid_flag) {
    // The shapes and orientations of ellipsoids live in AtomVecEllipsoid's bonus array, whose
    // header Debian does not ship; compute property/atom reads it for us, per atom.
    shape_compute = std::string(id) + "_osao_shapes";
    modify->add_compute(shape_compute + " all property/atom shapex shapey shapez quatw quati " +
                        "quatj quatk");
  }
  if (comm->me != 0 || !own_log) return;
  utils::logmesg(lmp, prefix() + "rendering group " + std::string(group->names[igroup]) +
                          " every " + std::to_string(nevery) + " steps to " + pattern + "\n");
  if (!partition().empty())
    utils::logmesg(lmp, prefix() + "partition " + std::to_string(universe->iworld) + " of " +
                            std::to_string(universe->nworlds) +
                            " (-partition): its own stream, named with " + partition() + "\n");
  for (const std::string &note : line.notes) utils::logmesg(lmp, prefix() + note + "\n");
  std::istringstream notes(osao_setting(context, "notes"));
  for (std::string note; std::getline(notes, note);) utils::logmesg(lmp, prefix() + note + "\n");
}

// Under -partition, each partition's files are named with its number, as log.lammps.N.
std::string FixOSAO::partition() const
{
  return universe->nworlds > 1 ? "p" + std::to_string(universe->iworld) : "";
}

std::string FixOSAO::prefix() const
{
  return "fix osao (" + std::string(id) + "): ";
}

// A clash found after osao_initialize: the context goes first (collective), then LAMMPS stops.
void FixOSAO::fail(const std::string &why)
{
  osao_finalize(context);
  context = nullptr;
  error->all(FLERR, prefix() + why);
}

// Settings that clash with the run, refused at the fix line rather than resolved in silence.
void FixOSAO::check_settings()
{
  const std::string every = osao_setting(context, "every");
  if (every != std::to_string(nevery))
    fail("`every " + every + "` (on the fix line or in its deck file) clashes with N = " +
         std::to_string(nevery) + ", the fix's interval; remove it");
  const std::string view = osao_setting(context, "view");
  if (domain->dimension == 2 && view != "0 0")
    fail("`view " + view +
         "` on a 2-D run: the fix draws a 2-D run from above (view 0 0 up 0 1 "
         "0, as dump image); remove it");
  const std::string highest = osao_setting(context, "highest_type");
  if (!highest.empty() && std::atol(highest.c_str()) > atom->ntypes)
    fail(highest.substr(highest.find(' ') + 1) + " names atom type " +
         highest.substr(0, highest.find(' ')) + ", but this run has " +
         std::to_string(atom->ntypes) + (atom->ntypes == 1 ? " atom type" : " atom types") +
         "; use 1.." + std::to_string(atom->ntypes) + " or * for all");
}

// `radius`/`diameter`/`adiam`/`element` sizes per type. In a sphere style they replace the
// per-atom radius of the types they name (said once); other types keep the per-atom radius.
void FixOSAO::read_type_sizes()
{
  std::istringstream sizes(osao_setting(context, "radius"));
  std::string entry, named;
  while (sizes >> entry) {
    const int type = std::atoi(entry.c_str());
    if (type < 1 || type > atom->ntypes) continue;
    if (int(type_size.size()) <= type) type_size.resize(type + 1, 0.0);
    type_size[type] = std::atof(entry.c_str() + entry.find(':') + 1);
    named += (named.empty() ? "" : " ") + std::to_string(type);
  }
  int covered = 0;
  for (double r : type_size) covered += r > 0;
  sizes_cover_types = covered == atom->ntypes;
  if (comm->me == 0 && !named.empty() && atom->radius_flag)
    utils::logmesg(lmp, prefix() + "the sizes the settings give atom type" +
                            (covered > 1 ? "s " : " ") + named +
                            " replace the per-atom radius of this atom style" +
                            (sizes_cover_types ? "" : "; the other types keep it") + "\n");
}

/* ---------------------------------------------------------------------- */

FixOSAO::~FixOSAO()
{
  // LAMMPS may be taking itself down: the summary was printed at post_run.
  osao_set_log_callback(context, nullptr, nullptr);
  osao_finalize(context);
  if (!shape_compute.empty() && modify->find_compute(shape_compute) >= 0)
    modify->delete_compute(shape_compute);
}

/* ----------------------------------------------------------------------
   Bodies, lines and triangles have no impostor: said once, at the fix line, what is drawn
------------------------------------------------------------------------- */

void FixOSAO::say_what_is_drawn() const
{
  if (comm->me != 0) return;
  std::string what;
  auto add = [&](int flag, const char *kind) {
    if (flag) what += std::string(what.empty() ? "" : ", ") + kind;
  };
  add(atom->body_flag, "bodies");
  add(atom->line_flag, "line segments");
  add(atom->tri_flag, "triangles");
  if (what.empty()) return;
  // The size as read_type_sizes said it: the settings' per type where they give one.
  const std::string size = sizes_cover_types ? "the sizes the settings give their types"
                           : type_size.empty()
                               ? "their per-atom radius (the sphere around each)"
                               : "their per-atom radius, or the size the settings give their type";
  error->warning(FLERR, prefix() + "atom_style " + std::string(atom->atom_style) + ": " + what +
                            " are drawn as spheres of " + size + "; dump image draws their shapes");
}

/* ---------------------------------------------------------------------- */

int FixOSAO::setmask()
{
  return END_OF_STEP | MIN_POST_FORCE;
}

/* ---------------------------------------------------------------------- */

void FixOSAO::init()
{
  check_box();
  resolve_scalar(true);
}

// The density volume is a grid over the box's bounds: it cannot wrap a tilted cell.
void FixOSAO::check_box()
{
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  if (domain->triclinic && periodic && std::string(osao_setting(context, "ao_periodic")) == "yes")
    fail("`ao_periodic yes` cannot wrap the density volume of a triclinic box (the volume covers "
         "the cell's bounds, whose faces are not its periodic faces); write `ao_periodic no` (the "
         "default)");
}

/* ---------------------------------------------------------------------- */

void FixOSAO::setup(int)
{
  // As dump image: a picture at set-up when the step is a multiple of N, but not a step drawn at
  // the end of the previous run (its atoms have not moved). `run 0`, which does nothing else,
  // draws at any step and always: the atoms may have changed since (set, displace_atoms,
  // read_dump); osao replaces a frame of the same step.
  const bigint step = update->ntimestep;
  setup_rendered = -1;
  // `run 0` sets nsteps to 0 and the first and last step to this one; rerun, whose set-ups this
  // also is, leaves nsteps as the last command did (or unset) and spans its snapshots.
  const bool run0 = update->nsteps == 0 && update->firststep == update->laststep;
  if (run0 || (step != end_rendered && step % nevery == 0)) {
    render();
    setup_rendered = step;
  }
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
  const std::string what = prefix() + "color_by " + q + ": ";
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
  // rerun calls setup and then end_of_step for each snapshot, at the same step: drawn once.
  if (update->ntimestep != setup_rendered) render();
  end_rendered = update->ntimestep;
}

/* ----------------------------------------------------------------------
   minimize: LAMMPS calls no end_of_step, and several force evaluations (a line search) share
   an iteration's step; the last of them is the state dump image writes after the iteration.
   Each evaluation of a step that is a multiple of N is held (a copy of the atoms) and drawn when
   the next step begins; the final state is drawn at post_run.
------------------------------------------------------------------------- */

void FixOSAO::min_setup(int)
{
  held.step = -1;
  if (update->ntimestep % nevery == 0 && update->ntimestep != end_rendered) render();
  if (source == Source::compute || source == Source::variable)
    modify->addstep_compute(next_render_step());
}

void FixOSAO::min_post_force(int)
{
  const bigint step = update->ntimestep;
  if (held.step >= 0 && held.step != step) render(&held), held.step = -1;
  if (step % nevery == 0) hold();
}

// This step's atoms, copied (osao reads the arrays only inside osao_execute).
void FixOSAO::hold()
{
  const osao_particles p = particles(nullptr);
  const size_t n = p.count;
  auto copy = [n](const void *from, size_t stride, std::vector<double> &to, int columns) {
    to.resize(n * size_t(columns));
    if (!from) return to.clear();
    for (size_t i = 0; i < n; ++i)
      std::memcpy(&to[i * columns], static_cast<const char *>(from) + i * stride,
                  sizeof(double) * size_t(columns));
  };
  copy(p.x, p.position_stride, held.x, 3);
  copy(p.radius, p.radius_stride, held.radius, 1);
  copy(p.scalar, p.scalar_stride, held.scalar, 1);
  copy(p.shape, p.shape_stride, held.shape, 3);
  copy(p.orientation, p.orientation_stride, held.orientation, 4);
  held.type.assign(atom->type, atom->type + n);
  held.mask.assign(p.mask, p.mask ? p.mask + n : p.mask);
  held.step = update->ntimestep;
}

/* ---------------------------------------------------------------------- */

// Per-atom radii for osao: LAMMPS's own (zero-copy), the deck's per type where it gives them
// (a copy), or none (every type sized by the deck: osao's table).
const double *FixOSAO::radius_values(size_t &stride)
{
  stride = sizeof(double);
  if (!atom->radius_flag || !atom->radius || sizes_cover_types) return nullptr;
  if (type_size.empty()) return atom->radius;
  const int nlocal = atom->nlocal;
  radius_copy.resize(size_t(nlocal));
  for (int i = 0; i < nlocal; ++i) {
    const int t = atom->type[i];
    radius_copy[i] = t < int(type_size.size()) && type_size[t] > 0 ? type_size[t] : atom->radius[i];
  }
  return radius_copy.data();
}

// The atoms of a frame: LAMMPS's arrays (owned atoms, no copy where LAMMPS has them as osao
// reads them), or a held copy.
osao_particles FixOSAO::particles(const Held *h)
{
  osao_particles p{};
  p.real = OSAO_FLOAT64;
  p.position_stride = 3 * sizeof(double);
  p.type_stride = sizeof(int);
  p.radius_stride = p.scalar_stride = sizeof(double);
  p.mask_stride = 1;
  static_assert(sizeof(int) == sizeof(int32_t), "LAMMPS atom types are int32");
  if (h) {
    p.count = h->type.size();
    const double *x = p.count ? h->x.data() : nullptr;
    p.x = x, p.y = x ? x + 1 : nullptr, p.z = x ? x + 2 : nullptr;
    p.type = reinterpret_cast<const int32_t *>(h->type.data());
    p.radius = h->radius.empty() ? nullptr : h->radius.data();
    p.scalar = h->scalar.empty() ? nullptr : h->scalar.data();
    p.mask = h->mask.empty() ? nullptr : h->mask.data();
    if (!h->shape.empty()) {
      p.shape = h->shape.data(), p.shape_stride = 3 * sizeof(double);
      p.orientation = h->orientation.data(), p.orientation_stride = 4 * sizeof(double);
    }
    return p;
  }
  const int nlocal = atom->nlocal;
  p.count = size_t(nlocal);
  double *x = nlocal > 0 ? &atom->x[0][0] : nullptr;
  p.x = x, p.y = x ? x + 1 : nullptr, p.z = x ? x + 2 : nullptr;
  p.type = reinterpret_cast<const int32_t *>(atom->type);
  p.radius = radius_values(p.radius_stride);
  p.scalar = scalar_values(p.scalar_stride);
  if (!shape_compute.empty()) ellipsoid_arrays(p);
  if (igroup != 0) {    // group "all" draws every owned atom: no mask
    group_mask.resize(size_t(nlocal));
    const int *mask = atom->mask;
    for (int i = 0; i < nlocal; ++i) group_mask[i] = (mask[i] & groupbit) ? 1 : 0;
    p.mask = group_mask.data();
  }
  return p;
}

void FixOSAO::render(const Held *held_atoms)
{
  if (!context) return;
  const bigint step = held_atoms ? held_atoms->step : update->ntimestep;
  const osao_particles p = particles(held_atoms);
  // A triclinic cell as LAMMPS holds it: boxlo, boxhi and the tilt; x is in box coordinates
  // outside neighbour-list builds.
  osao_box box{};
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = domain->boxlo[a];
    box.hi[a] = domain->boxhi[a];
    box.periodic[a] = domain->periodicity[a];
  }
  if (domain->triclinic)
    box.tilt[0] = domain->xy, box.tilt[1] = domain->xz, box.tilt[2] = domain->yz;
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
    error->all(FLERR, prefix() + "step " + std::to_string(step) + ": " + osao_last_error(context));
  // An empty group draws the box alone: said once, as it may fill later (fix pour, deposit).
  // The frame's own count (summed over the ranks in osao's reductions), not group->count: that
  // would be one more pass and collective every frame.
  osao_frame_report report{};
  if (!empty_group_said && status == OSAO_OK && osao_last_report(context, &report) == OSAO_OK &&
      report.step == step && !report.dropped && report.particles == 0) {
    empty_group_said = true;
    if (comm->me == 0)
      error->warning(FLERR, prefix() + "group " + std::string(group->names[igroup]) +
                                " has no atoms at step " + std::to_string(step) +
                                ": the picture shows no atoms until it has some (said once)");
  }
}

// Per owned atom: semi-axes (property/atom gives diameters; 0 0 0 for a point particle, which
// osao draws as a sphere) and the quaternion, zero-copy from the compute's rows.
void FixOSAO::ellipsoid_arrays(osao_particles &p)
{
  const int nlocal = atom->nlocal;
  const int index = modify->find_compute(shape_compute);
  if (index < 0 || nlocal == 0) return;
  Compute *c = modify->compute[index];
  c->compute_peratom();
  double **rows = c->array_atom;
  if (!rows) return;
  semi_axes.resize(3 * size_t(nlocal));
  for (int i = 0; i < nlocal; ++i)
    for (int k = 0; k < 3; ++k) semi_axes[3 * size_t(i) + k] = 0.5 * rows[i][k];
  p.shape = semi_axes.data();
  p.shape_stride = 3 * sizeof(double);
  p.orientation = &rows[0][3];    // LAMMPS allocates per-atom arrays as one block of rows
  p.orientation_stride = 7 * sizeof(double);
}

/* ---------------------------------------------------------------------- */

void FixOSAO::post_run()
{
  if (update->whichflag == 2) {    // minimize: the held step, then the final state
    if (held.step >= 0 && held.step != update->ntimestep) render(&held);
    held.step = -1;
    render();
    end_rendered = update->ntimestep;
  }
  // The frames written behind the run are in place, and said, before its summary.
  const osao_status flushed = osao_flush(context);
  if (flushed != OSAO_OK && flushed != OSAO_SKIPPED)    // only with `on_error abort`
    error->all(FLERR, prefix() + osao_last_error(context));
  osao_frame_report report{};
  if (comm->me != 0 || !own_log || osao_last_report(context, &report) != OSAO_OK) return;
  char line[256];
  std::snprintf(line, sizeof line, "%lld frames written, %lld failed, %.2f s in osao so far\n",
                report.frames, report.failures, report.seconds);
  utils::logmesg(lmp, prefix() + line);
}

/* ---------------------------------------------------------------------- */

void FixOSAO::osao_warning(const std::string &message)
{
  if (comm->me == 0) error->warning(FLERR, prefix() + message);
}

void FixOSAO::osao_line(const std::string &line)
{
  utils::logmesg(lmp, prefix() + line + "\n");
}
