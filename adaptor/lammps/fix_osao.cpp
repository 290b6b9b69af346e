/* fix osao: see fix_osao.h. The deck text the fix hands to osao_initialize is
 *
 *   every N, output PATTERN, the fix's own defaults (log host, schedule caller; for 2-D runs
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
#include <osao/osao_query.h>

#include <dirent.h>
#include <fcntl.h>
#include <mpi.h>
#include <sys/stat.h>
#include <unistd.h>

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
  // The group's atoms are read from atom->mask at each frame: a dynamic group (the way to draw
  // what `dump_modify thresh` or a region selects) is drawn as it is then.
  dynamic_group_allow = 1;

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
  // The fix line's `log FILE`, before osao opens it (the last one is the one that counts).
  std::string fix_log;
  for (size_t k = 0; k + 1 < line.rest.size(); ++k)
    if (line.rest[k] == "log") fix_log = line.rest[k + 1];
  check_log(fix_log, false);
  for (const auto &[name, a] : line.group_opacity) {
    const int g = group->find(name);
    if (g < 0)
      error->all(FLERR, prefix() + "opacity: there is no group '" + name +
                            "': define it with a group command before this fix, or give an atom "
                            "type (opacity TYPE A)");
    group_opacity.push_back({group->bitmask[g], a});
    opacity_groups.push_back(name);
  }

  osao_status status = osao_initialize(nullptr, text.c_str(), MPI_Comm_c2f(world), &context);
  if (status != OSAO_OK || !context) {
    context = nullptr;
    error->all(FLERR, prefix() + osao_last_error(nullptr));
  }
  // What the fix itself needs of the settings, after the deck file and the fix line.
  pattern = osao_setting_output(context);
  own_log = std::string(osao_setting_log(context)) == "host";
  quiet = std::string(osao_setting_log(context)) == "none";
  scalar_name = osao_setting_color_by(context);
  check_settings();
  check_log(osao_setting_log(context), true);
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
  // The fix's own notes go to LAMMPS's screen and log.lammps whatever osao's `log` (they were
  // lost with `log FILE` or `screen`); osao's own go where its log goes, here with `log host`.
  if (comm->me != 0 || quiet) return;
  utils::logmesg(lmp, prefix() + "rendering group " + std::string(group->names[igroup]) +
                          " every " + std::to_string(nevery) + " steps to " + pattern + "\n");
  if (!partition().empty())
    utils::logmesg(lmp, prefix() + "partition " + std::to_string(universe->iworld) + " of " +
                            std::to_string(universe->nworlds) +
                            " (-partition): its own stream, named with " + partition() + "\n");
  for (const std::string &note : line.notes) utils::logmesg(lmp, prefix() + note + "\n");
  if (!own_log) return;
  std::istringstream notes(osao_setting_notes(context));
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

// A clash found after osao_initialize, or a failure under `on_error abort`: the context goes
// first (collective: its frames in flight are written, a stream that drew none takes back its
// files, the lock goes), then LAMMPS stops, which ends the process without the fix's destructor.
void FixOSAO::fail(const std::string &why)
{
  osao_finalize(context);
  context = nullptr;
  error->all(FLERR, prefix() + why);
}

// Settings that clash with the run, refused at the fix line rather than resolved in silence.
void FixOSAO::check_settings()
{
  const std::string every = std::to_string(osao_setting_every(context));
  if (every != std::to_string(nevery))
    fail("`every " + every + "` (on the fix line or in its deck file) clashes with N = " +
         std::to_string(nevery) + ", the fix's interval; remove it");
  double theta = 0, phi = 0;
  osao_setting_view(context, &theta, &phi);
  char view[64];
  std::snprintf(view, sizeof view, "%g %g", theta, phi);
  if (domain->dimension == 2 && std::string(view) != "0 0")
    fail("`view " + std::string(view) +
         "` on a 2-D run: the fix draws a 2-D run from above (view 0 0 up 0 1 "
         "0, as dump image); remove it");
  const char *where = "";
  const int highest = osao_setting_highest_type(context, &where);
  if (highest > atom->ntypes)
    fail(std::string(where) + " names atom type " + std::to_string(highest) +
         ", but this run has " + std::to_string(atom->ntypes) +
         (atom->ntypes == 1 ? " atom type" : " atom types") + "; use 1.." +
         std::to_string(atom->ntypes) + " or * for all");
}

// `log FILE` naming a file LAMMPS writes (log.lammps, -screen's file, a dump's) or reads (the
// input): osao's lines went into it, between a dump's snapshots, so that the dump no longer read
// back. The fix line's `log` before osao opens it; the settings' (a deck file's too) after, and
// at each run's set-up (a dump opens its file when a run sets up). Collective.
void FixOSAO::check_log(const std::string &log, bool opened)
{
  int fd = -1;
  std::string why = comm->me == 0 ? log_clash(log, opened, fd) : "";
  int n = int(why.size());
  MPI_Bcast(&n, 1, MPI_INT, 0, world);
  why.resize(size_t(n));
  MPI_Bcast(why.data(), n, MPI_CHAR, 0, world);
  if (why.empty()) return;
  if (!opened || !context) error->all(FLERR, prefix() + why);
  // osao's log file is taken away first (onto /dev/null): what it says as it closes (its
  // summary) must not go into LAMMPS's file either.
  if (fd >= 0) {
    const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
    if (null >= 0) ::dup2(null, fd), ::close(null);
  }
  fail(why);
}

// Rank 0's: why the log cannot be `log` ("" if it can). `opened`: osao holds it open; `fd` is
// then set to osao's descriptor of it (the one opened for appending that is not LAMMPS's log).
std::string FixOSAO::log_clash(const std::string &log, bool opened, int &fd) const
{
  if (log.empty() || log == "none" || log == "host" || log == "screen") return "";
  struct stat st {};
  if (::stat(log.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return "";    // not there yet
  const auto same = [&](const struct stat &o) {
    return o.st_dev == st.st_dev && o.st_ino == st.st_ino;
  };
  const auto is_log = [&](FILE *f) {
    struct stat o {};
    return f && ::fstat(fileno(f), &o) == 0 && same(o);
  };
  // Every descriptor of the process on that file (a dump's, fix print's, the input script's,
  // LAMMPS's log, osao's own).
  int open = 0;
  if (DIR *fds = ::opendir("/proc/self/fd")) {
    while (const dirent *e = ::readdir(fds)) {
      struct stat o {};
      const std::string link = std::string("/proc/self/fd/") + e->d_name;
      if (e->d_name[0] == '.' || ::stat(link.c_str(), &o) != 0 || !same(o)) continue;
      ++open;
      const int k = std::atoi(e->d_name);
      const int flags = ::fcntl(k, F_GETFL);
      const auto lammps_s = [&](FILE *f) { return f && fileno(f) == k; };
      if (opened && fd < 0 && flags >= 0 && (flags & O_APPEND) && !lammps_s(lmp->logfile) &&
          !lammps_s(universe->ulogfile) && !lammps_s(lmp->screen) && !lammps_s(universe->uscreen))
        fd = k;
    }
    ::closedir(fds);
  }
  const std::string refused = "keyword 'log': the log '" + log + "' is ";
  const std::string instead =
      "; osao's lines would be written into it: give the log another name (or `log host`: "
      "osao's lines in LAMMPS's own log)";
  if (is_log(lmp->logfile) || is_log(universe->ulogfile))
    return refused + "LAMMPS's log file" + instead;
  if (is_log(lmp->screen) || is_log(universe->uscreen))
    return refused + "LAMMPS's screen output" + instead;
  if (open > (opened ? 1 : 0))
    return refused +
           "a file LAMMPS has open (a dump's file, another fix's output, the input script)" +
           instead;
  fd = -1;
  return "";
}

// `radius`/`diameter`/`adiam`/`element` sizes per type. In a sphere style they replace the
// per-atom radius of the types they name (said once); other types keep the per-atom radius.
void FixOSAO::read_type_sizes()
{
  std::string named;
  for (int type = 1; type <= atom->ntypes; ++type) {
    const double radius = osao_setting_type_radius(context, type);
    if (radius <= 0) continue;
    if (int(type_size.size()) <= type) type_size.resize(type + 1, 0.0);
    type_size[type] = radius;
    named += (named.empty() ? "" : " ") + std::to_string(type);
  }
  int covered = 0;
  for (double r : type_size) covered += r > 0;
  sizes_cover_types = covered == atom->ntypes;
  if (comm->me == 0 && !quiet && !named.empty() && atom->radius_flag)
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
  for (size_t k = 0; k < opacity_groups.size();) {
    const int g = group->find(opacity_groups[k]);
    if (g >= 0) {
      group_opacity[k++].first = group->bitmask[g];
      continue;
    }
    // Said, not refused: a deck's later stage must not end the run for a picture's setting.
    if (comm->me == 0)
      error->warning(FLERR, prefix() + "opacity: the group '" + opacity_groups[k] +
                                "' is gone (group ... delete): its atoms are drawn by their "
                                "types' opacity from here on");
    group_opacity.erase(group_opacity.begin() + long(k));
    opacity_groups.erase(opacity_groups.begin() + long(k));
    // None left: osao must not read the last frame's per-atom opacities again.
    if (group_opacity.empty() && context) osao_set_opacity(context, nullptr, sizeof(float));
  }
  check_box();
  resolve_scalar(true);
  check_label_values();
  if (context && osao_setting_bonds(context) && atom->molecular != Atom::MOLECULAR &&
      !no_bonds_said && comm->me == 0) {
    error->warning(FLERR,
                   prefix() + "`bond` draws bonds, but atom style " + atom->atom_style +
                       " has none (a molecular style such as bond or full has them): no bonds "
                       "are drawn (said once)");
    no_bonds_said = true;
  }
}

// The labels' {v_NAME}: equal-style variables, which exist by the time a run starts (they may
// be defined after the fix line).
void FixOSAO::check_label_values()
{
  label_values.clear();
  std::istringstream names(osao_setting_label_values(context));
  for (std::string name; names >> name;) {
    const int ivar = input->variable->find(name.c_str());
    if (ivar < 0)
      fail("a label shows {v_" + name + "}, but there is no variable " + name +
           "; define it (variable " + name + " equal ...) before the run");
    if (!input->variable->equalstyle(ivar))
      fail("a label shows {v_" + name + "}, but variable " + name +
           " is not equal-style (a single number each step); define it with `variable " + name +
           " equal ...`");
    label_values.push_back(name);
  }
}

// Their values at this step, for the frame's labels (as fix print evaluates its variables); the
// computes they use are told of the next frame's step.
std::vector<double> FixOSAO::label_values_now()
{
  std::vector<double> values;
  if (label_values.empty()) return values;
  modify->clearstep_compute();
  for (const std::string &name : label_values) {
    const int ivar = input->variable->find(name.c_str());
    values.push_back(ivar >= 0 ? input->variable->compute_equal(ivar) : 0.0);
  }
  modify->addstep_compute(next_render_step());
  return values;
}

void FixOSAO::set_label_values(const std::vector<double> &values)
{
  for (size_t k = 0; k < values.size() && k < label_values.size(); ++k)
    osao_set_value(context, label_values[k].c_str(), values[k]);
}

// Computes such as pe/atom, and pe in an equal-style variable, only tally on steps they were
// told of in advance: those `color_by` or a label reads.
bool FixOSAO::computes_needed() const
{
  return source == Source::compute || source == Source::variable || !label_values.empty();
}

// The density volume is a grid over the box's bounds: it cannot wrap a tilted cell.
void FixOSAO::check_box()
{
  const bool periodic = domain->xperiodic || domain->yperiodic || domain->zperiodic;
  if (domain->triclinic && periodic && osao_setting_ao_periodic(context))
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
  if (context) check_log(osao_setting_log(context), true);
  if (run0 || (step != end_rendered && step % nevery == 0)) {
    render();
    setup_rendered = step;
  }
  if (computes_needed()) modify->addstep_compute(next_render_step());
}

bigint FixOSAO::next_render_step() const
{
  return (update->ntimestep / nevery + 1) * nevery;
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
  if (computes_needed()) modify->addstep_compute(next_render_step());
}

void FixOSAO::min_post_force(int)
{
  const bigint step = update->ntimestep;
  if (held.step >= 0 && held.step != step) render(&held), held.step = -1;
  if (step % nevery == 0) hold();
}

// This step's atoms, copied (osao reads the arrays only inside osao_execute), and with bonds
// their bonds and the ghosts those reach (positions, types, radii, mask, opacity).
void FixOSAO::hold()
{
  const osao_particles p = particles(nullptr);
  const bool bonded = draws_bonds();
  const size_t n = p.count, nall = n + (bonded ? size_t(atom->nghost) : 0);
  auto copy = [](const void *from, size_t stride, size_t count, std::vector<double> &to,
                 int columns) {
    to.resize(count * size_t(columns));
    if (!from) return to.clear();
    for (size_t i = 0; i < count; ++i)
      std::memcpy(&to[i * columns], static_cast<const char *>(from) + i * stride,
                  sizeof(double) * size_t(columns));
  };
  copy(p.x, p.position_stride, nall, held.x, 3);
  copy(p.radius, p.radius_stride, nall, held.radius, 1);
  copy(p.scalar, p.scalar_stride, n, held.scalar, 1);
  copy(p.shape, p.shape_stride, n, held.shape, 3);
  copy(p.orientation, p.orientation_stride, n, held.orientation, 4);
  held.count = n;
  held.type.assign(atom->type, atom->type + nall);
  held.mask.assign(p.mask, p.mask ? p.mask + nall : p.mask);
  const float *opacity = opacity_values();
  held.opacity.assign(opacity, opacity ? opacity + nall : opacity);
  held.bond_pairs.clear(), held.bond_types.clear();
  if (bonded) {
    bond_list();
    held.bond_pairs = bond_pairs, held.bond_types = bond_types;
  }
  held.box = current_box();
  held.values = label_values_now();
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
  // With bonds, the ghosts' radii too: a bond's width may be its thinner atom's.
  const int nall = atom->nlocal + (draws_bonds() ? atom->nghost : 0);
  radius_copy.resize(size_t(nall));
  for (int i = 0; i < nall; ++i) {
    const int t = atom->type[i];
    radius_copy[i] = t < int(type_size.size()) && type_size[t] > 0 ? type_size[t] : atom->radius[i];
  }
  return radius_copy.data();
}

// Per-atom opacity from the fix line's `opacity GROUP A` (of an atom in several, the last
// group's), -1 (its type's) elsewhere, owned atoms first (then the ghosts, with bonds); null
// without any.
const float *FixOSAO::opacity_values()
{
  if (group_opacity.empty()) return nullptr;
  // With bonds, the ghosts' too: a bond to an atom not drawn is not drawn.
  const int nall = atom->nlocal + (draws_bonds() ? atom->nghost : 0);
  opacity_copy.assign(size_t(nall), -1.0f);
  for (int i = 0; i < nall; ++i)
    for (const auto &[bit, a] : group_opacity)
      if (atom->mask[i] & bit) opacity_copy[i] = a;
  return opacity_copy.data();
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
    p.count = h->count;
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
    // With bonds, the ghosts' too: a bond is drawn when both of its atoms are in the group.
    const int nall = nlocal + (draws_bonds() ? atom->nghost : 0);
    group_mask.resize(size_t(nall));
    const int *mask = atom->mask;
    for (int i = 0; i < nall; ++i) group_mask[i] = (mask[i] & groupbit) ? 1 : 0;
    p.mask = group_mask.data();
  }
  return p;
}

// A triclinic cell as LAMMPS holds it: boxlo, boxhi and the tilt; x is in box coordinates
// outside neighbour-list builds.
osao_box FixOSAO::current_box() const
{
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
  return box;
}

void FixOSAO::render(const Held *held_atoms)
{
  if (!context) return;
  const bigint step = held_atoms ? held_atoms->step : update->ntimestep;
  const osao_particles p = particles(held_atoms);
  const osao_box box = held_atoms ? held_atoms->box : current_box();
  const double time = update->atime + double(step - update->atimestep) * update->dt;

  // Bonds from LAMMPS's topology, or those a minimization's held copy took with its ghosts.
  osao_bonds bonds{};
  if (held_atoms || draws_bonds()) {
    if (!held_atoms) bond_list();
    const std::vector<int> &pairs = held_atoms ? held_atoms->bond_pairs : bond_pairs;
    const std::vector<int> &types = held_atoms ? held_atoms->bond_types : bond_types;
    bonds.count = types.size();
    bonds.ghost_count =
        held_atoms ? held_atoms->type.size() - held_atoms->count : size_t(atom->nghost);
    bonds.atoms = pairs.data();
    bonds.stride = 2 * sizeof(int);
    bonds.type = types.data();
    bonds.type_stride = sizeof(int);
  }
  set_label_values(held_atoms ? held_atoms->values : label_values_now());
  if (!group_opacity.empty())
    osao_set_opacity(context, held_atoms ? held_atoms->opacity.data() : opacity_values(),
                     sizeof(float));
  const osao_status status =
      osao_execute_bonded(context, step, time, &p, bonds.count ? &bonds : nullptr, &box);
  if (status != OSAO_OK && status != OSAO_SKIPPED)    // only with `on_error abort`
    fail("step " + std::to_string(step) + ": " + osao_last_error(context));
  // No atoms yet draws the box alone: said once, as they may come later (fix pour, deposit).
  // Atoms that are there and all left out (an empty group, a slice, opacity 0) osao says itself
  // ("none of the N particles is drawn"); this said them too, as an empty group even where a
  // slice had left them out.
  if (!no_atoms_said && status == OSAO_OK && atom->natoms == 0) {
    no_atoms_said = true;
    if (comm->me == 0)
      error->warning(FLERR, prefix() + "no atoms at step " + std::to_string(step) +
                                ": the picture shows none until there are some (said once)");
  }
}

// Whether this frame has bonds to draw: the deck asks for them and the atoms have a topology.
bool FixOSAO::draws_bonds() const
{
  return context && osao_setting_bonds(context) && atom->molecular == Atom::MOLECULAR &&
         atom->nspecial && atom->special;
}

// The owned atoms' bonds as osao reads them (osao_bonds), from each atom's 1-2 neighbours
// (atom->special: every rank has them for its owned atoms, whatever newton_bond says, which
// decides where LAMMPS stores the bond itself). A bond between two owned atoms once; one whose
// partner is a ghost (another rank's atom or a periodic image) from this side: osao draws the
// half at the owned atom, and the partner's owner draws its own half from its own list.
void FixOSAO::bond_list()
{
  bond_pairs.clear();
  bond_types.clear();
  const int nlocal = atom->nlocal;
  const tagint *tag = atom->tag;
  for (int i = 0; i < nlocal; ++i)
    for (int k = 0; k < atom->nspecial[i][0]; ++k) {
      const tagint partner = atom->special[i][k];
      const int j = atom->map(partner);
      if (j < 0 || (j < nlocal && tag[i] > partner)) continue;
      bond_pairs.push_back(i);
      bond_pairs.push_back(j);
      bond_types.push_back(bond_type(i, j));
    }
}

// The type of the bond between owned atom i and atom j, from the atom that stores it (i, or
// the owned copy of j); 1 where another rank stores it (newton_bond on), whose type this rank
// does not know: `bond type` colours and widths under MPI need newton_bond off.
int FixOSAO::bond_type(int i, int j) const
{
  auto stored = [this](int a, tagint other) {
    for (int m = 0; m < atom->num_bond[a]; ++m)
      if (atom->bond_atom[a][m] == other) return atom->bond_type[a][m];
    return INT_MIN;
  };
  int t = stored(i, atom->tag[j]);
  if (t != INT_MIN) return t;
  for (int o = j; o >= 0; o = atom->sametag[o])
    if (o < atom->nlocal) {
      t = stored(o, atom->tag[i]);
      if (t != INT_MIN) return t;
    }
  return 1;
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
    fail(osao_last_error(context));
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
