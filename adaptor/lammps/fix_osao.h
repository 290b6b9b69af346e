/* fix osao: in-situ images of a LAMMPS run, rendered by osao.
 *
 *   fix ID group-ID osao N PATTERN keyword value ...
 *
 *   N        render every N steps: at a run's set-up when the step is a multiple of N and
 *            always for `run 0`; during `minimize` every N iterations and the final state
 *   PATTERN  image files, e.g. frames/melt.*.png ('*' becomes the step, 9 digits)
 *   keyword value ...  the osao deck keywords, spelled as in docs/deck.md
 *            (size 1280 720 view 60 -30 zoom 1.5 color 1 steelblue adiam 1 1.2 ao fragment ...)
 *            deck FILE reads more keywords from a deck file (fix-line keywords win)
 *
 *   color_by Q MAP MIN MAX  colours atoms by the per-atom quantity Q: x y z vx vy vz fx fy fz
 *            q mass radius id type mol, c_ID or c_ID[N] (a per-atom compute), f_ID or f_ID[N]
 *            (a per-atom fix), v_NAME (an atom-style variable)
 *
 * Only atoms in the group are drawn. atom_style ellipsoid: atoms with a shape are drawn as
 * oriented ellipsoids; bodies, lines and triangles as spheres of their per-atom radius (one
 * warning at the fix line says so). The fix keeps the schedule and hands osao each step to draw
 * (`schedule caller`). */
#ifdef FIX_CLASS
// clang-format off
FixStyle(osao,FixOSAO);
// clang-format on
#else

#ifndef LMP_FIX_OSAO_H
#define LMP_FIX_OSAO_H

#include "fix.h"

#include <osao/osao.h>

#include <cstdint>
#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixOSAO : public Fix {
public:
  FixOSAO(class LAMMPS *, int, char **);
  ~FixOSAO() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void end_of_step() override;
  void post_run() override;
  void min_setup(int) override;
  void min_post_force(int) override;

  // For osao's callbacks: a warning or error (rank 0 prints it as a LAMMPS warning), and a
  // progress line (rank 0 only).
  void osao_warning(const std::string &message);
  void osao_line(const std::string &line);

private:
  // A frame's atoms: LAMMPS's arrays in place, or a copy held during minimization.
  struct Held {
    bigint step = -1;
    size_t count =
        0;    // owned atoms; with bonds the ghosts follow in x, radius, type, mask, opacity
    std::vector<double> x, radius, scalar, shape, orientation;
    std::vector<int> type, bond_pairs, bond_types;
    std::vector<std::uint8_t> mask;
    std::vector<float> opacity;
    osao_box box{};                // the cell then (fix box/relax changes it between iterations)
    std::vector<double> values;    // the labels' variables then, in label_values' order
  };
  void render(const Held *held = nullptr);
  osao_particles particles(const Held *held);
  void hold();
  void check_settings();
  // `log FILE` never a file LAMMPS writes or reads; `opened`: osao has opened it (collective)
  void check_log(const std::string &log, bool opened);
  std::string log_clash(const std::string &log, bool opened, int &fd) const;
  void read_type_sizes();
  const double *radius_values(size_t &stride);
  const float *opacity_values();
  [[noreturn]] void fail(const std::string &why);
  std::string prefix() const;
  std::string partition() const;    // "pN" under -partition, else ""
  void check_box();
  void resolve_scalar(bool at_init);    // at the fix line: no computes, fixes or variables yet
  const double *scalar_values(size_t &stride);
  void ellipsoid_arrays(osao_particles &p);
  void say_what_is_drawn() const;
  bool draws_bonds() const;
  void check_label_values();
  std::vector<double> label_values_now();
  void set_label_values(const std::vector<double> &values);
  osao_box current_box() const;
  bool computes_needed() const;
  void bond_list();
  int bond_type(int i, int j) const;
  bigint next_render_step() const;

  osao_context *context = nullptr;
  // The `color_by` quantity: its name, what it is, which compute/fix/variable, which column.
  enum class Source { none, atom, compute, fix, variable } source = Source::none;
  std::string scalar_name, scalar_id;
  int scalar_index = -1, scalar_column = 0;    // column: 0 = a vector, N = column N (1-based)
  std::vector<double> scalar_copy;             // values that LAMMPS does not store as doubles
  std::vector<std::uint8_t> group_mask;        // per owned atom: 1 = in the group; reused
  std::string shape_compute;                   // atom_style ellipsoid: our property/atom
  std::vector<double> semi_axes;               // per owned atom: 3 semi-axes (0: no shape)
  std::string pattern;                         // the output pattern (the last `output`)
  bool own_log = true;                         // the fix prints osao's progress lines to LAMMPS
  bool quiet = false;                          // `log none`: the fix says no notes either
  bigint end_rendered = -1;          // the step last drawn at a run's end: the next set-up skips it
  bigint setup_rendered = -1;        // the step this set-up drew: end_of_step skips it (rerun)
  Held held;                         // minimization: the last evaluation of a step to draw
  std::vector<double> type_size;     // per type: the radius the deck gives, 0 if none
  bool sizes_cover_types = false;    // every type has one: osao's table, no per-atom copy
  std::vector<double> radius_copy;    // per-atom radii: the deck's per type, else LAMMPS's
  // `opacity GROUP A` on the fix line: each group's bit and opacity, in the line's order (the
  // bits looked up again at each run: a group deleted and another made may take its bit), their
  // names, and the per-atom opacities they give (-1: the type's), reused.
  std::vector<std::pair<int, float>> group_opacity;
  std::vector<std::string> opacity_groups;
  std::vector<float> opacity_copy;
  bool no_atoms_said = false;
  bool no_bonds_said = false;                 // `bond` asked for in an atom style without bonds
  std::vector<int> bond_pairs, bond_types;    // this frame's bonds (bond_list), reused
  std::vector<std::string> label_values;      // the labels' {v_NAME} variables
};

}    // namespace LAMMPS_NS

#endif
#endif
