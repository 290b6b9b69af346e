/* fix osao: in-situ images of a LAMMPS run, rendered by osao.
 *
 *   fix ID group-ID osao N PATTERN keyword value ...
 *
 *   N        render every N steps (and at setup, when the step is a multiple of N)
 *   PATTERN  image files, e.g. frames/melt.*.png ('*' becomes the step, 9 digits)
 *   keyword value ...  the osao deck keywords, spelled as in docs/deck.md
 *            (size 1280 720 view 60 -30 zoom 1.5 color 1 steelblue adiam 1 1.2 ao fragment ...)
 *            deck FILE reads more keywords from a deck file (fix-line keywords win)
 *
 *   color_by Q MAP MIN MAX  colours atoms by the per-atom quantity Q: x y z vx vy vz fx fy fz
 *            q mass radius id type, c_ID or c_ID[N] (a per-atom compute), f_ID or f_ID[N]
 *            (a per-atom fix), v_NAME (an atom-style variable)
 *
 * Only atoms in the group are drawn. Triclinic boxes are refused. atom_style ellipsoid: atoms
 * with a shape are drawn as oriented ellipsoids; bodies, lines and triangles as spheres of their
 * per-atom radius (one warning at the fix line says so). */
#ifdef FIX_CLASS
// clang-format off
FixStyle(osao,FixOSAO);
// clang-format on
#else

#ifndef LMP_FIX_OSAO_H
#define LMP_FIX_OSAO_H

#include "fix.h"

#include <cstdint>
#include <string>
#include <vector>

struct osao_context;
struct osao_particles;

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

  // For osao's callbacks: a warning or error (rank 0 prints it as a LAMMPS warning), and a
  // progress line (rank 0 only).
  void osao_warning(const std::string &message);
  void osao_line(const std::string &line);

private:
  void render();
  void check_box() const;
  void resolve_scalar(bool at_init);    // at the fix line: no computes, fixes or variables yet
  const double *scalar_values(size_t &stride);
  void ellipsoid_arrays(osao_particles &p);
  void say_what_is_drawn() const;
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
  bigint last_rendered = -1;                   // a step rendered at the end of one run and at
                                               // the setup of the next is rendered once
};

}    // namespace LAMMPS_NS

#endif
#endif
