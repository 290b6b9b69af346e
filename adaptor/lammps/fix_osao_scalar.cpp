/* fix osao's `color_by QUANTITY`: which LAMMPS per-atom quantity (an atom attribute, a
 * compute's or a fix's per-atom vector or column, an atom-style variable) and its values at a
 * rendered step. The rest of the fix is in fix_osao.cpp. */

#include "fix_osao.h"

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
  // Refused with fail(): the context is finalized first, so that a stream that never drew takes
  // back its files (LAMMPS ends without the fix's destructor).
  const std::string what = "color_by " + q + ": ";
  char kind = 0;
  long long column = 0;
  bool bracket = false;
  if (!parse_reference(q, kind, scalar_id, column, bracket)) {
    static const std::vector<std::string> attributes = {"x",    "y",      "z",  "vx",   "vy",
                                                        "vz",   "fx",     "fy", "fz",   "q",
                                                        "mass", "radius", "id", "type", "mol"};
    if (std::find(attributes.begin(), attributes.end(), q) == attributes.end())
      fail(what + "not a per-atom quantity; use x y z vx vy vz fx fy fz q mass "
                  "radius id type mol, c_ID, c_ID[N], f_ID, f_ID[N] or v_NAME");
    if (q == "q" && !atom->q_flag) fail(what + "this atom style has no charge");
    if (q == "mol" && !atom->molecule_flag)
      fail(what + "this atom style has no molecule IDs (bond, angle, molecular, full have them)");
    if (q == "radius" && !atom->radius_flag) fail(what + "this atom style has no per-atom radius");
    source = Source::atom;
    return;
  }
  if (column < 0) fail(what + "no column " + q.substr(q.find('[')) + " (too large)");
  scalar_column = int(column);
  if (kind == 'v') {
    source = Source::variable;
    if (bracket) fail(what + "a variable takes no [N]");
    if (!at_init) return;
    scalar_index = input->variable->find(scalar_id.c_str());
    if (scalar_index < 0) fail(what + "no variable '" + scalar_id + "' (define it before the run)");
    if (!input->variable->atomstyle(scalar_index))
      fail(what + "variable '" + scalar_id + "' is not atom-style");
    return;
  }
  source = kind == 'c' ? Source::compute : Source::fix;
  if (!at_init) return;
  const std::string noun = kind == 'c' ? "compute" : "fix";
  scalar_index = kind == 'c' ? modify->find_compute(scalar_id) : modify->find_fix(scalar_id);
  if (scalar_index < 0)
    fail(what + "no " + noun + " '" + scalar_id + "' (define it before the run)");
  int peratom = 0, columns = 0;
  if (kind == 'c') {
    const Compute *c = modify->compute[scalar_index];
    peratom = c->peratom_flag, columns = c->size_peratom_cols;
  } else {
    const Fix *f = modify->fix[scalar_index];
    peratom = f->peratom_flag, columns = f->size_peratom_cols;
    if (peratom && nevery % f->peratom_freq != 0)
      fail(what + "fix " + scalar_id + " has per-atom values every " +
           std::to_string(f->peratom_freq) + " steps; render at a multiple of that");
    // Fixes end their steps in the order they were defined: one that makes its values then
    // (ave/atom divides its sums) but comes after this fix would be read half made.
    if (peratom && (modify->fmask[scalar_index] & FixConst::END_OF_STEP) &&
        scalar_index > modify->find_fix(id))
      fail(what + "fix " + scalar_id +
           " makes its per-atom values at the end of each step, after this fix, which is "
           "defined before it: the frames would show them half made; define fix " +
           scalar_id + " before this fix");
  }
  if (!peratom) fail(what + noun + " " + scalar_id + " has no per-atom values");
  if (scalar_column == 0 && columns > 0)
    fail(what + noun + " " + scalar_id + " has " + std::to_string(columns) +
         " per-atom columns; pick one with [N]");
  if (scalar_column > 0 && (columns == 0 || scalar_column > columns))
    fail(what + noun + " " + scalar_id + " has " +
         (columns ? std::to_string(columns) + " per-atom columns"
                  : std::string("a per-atom vector, not columns")) +
         "; no column " + std::to_string(scalar_column));
}

// nullptr when there is none. A rank without atoms still invokes the compute or variable:
// pe/atom under `newton on`, stress/atom and atom-style variables with sum() or count()
// communicate inside, so a rank that skipped them would leave the others waiting forever.
const double *FixOSAO::scalar_values(size_t &stride)
{
  const int nlocal = atom->nlocal;
  stride = sizeof(double);
  if (source == Source::none) return nullptr;
  const std::string &q = scalar_name;
  if (source == Source::atom) {
    if (nlocal == 0) return nullptr;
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
      scalar_copy[i] = q == "mass"  ? atom->mass[atom->type[i]]
                       : q == "id"  ? double(atom->tag[i])
                       : q == "mol" ? double(atom->molecule[i])
                                    : double(atom->type[i]);
    return scalar_copy.data();
  }
  if (source == Source::variable) {
    modify->clearstep_compute();
    scalar_copy.resize(size_t(nlocal));
    input->variable->compute_atom(scalar_index, igroup, scalar_copy.data(), 1, 0);
    modify->addstep_compute(next_render_step());
    return nlocal ? scalar_copy.data() : nullptr;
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
  if (nlocal == 0) return nullptr;
  if (scalar_column == 0) return vector;
  // LAMMPS allocates per-atom arrays as one block, rows after each other.
  stride = size_t(columns) * sizeof(double);
  return array ? &array[0][scalar_column - 1] : nullptr;
}
