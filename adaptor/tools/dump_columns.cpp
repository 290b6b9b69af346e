// See dump_columns.h.
#include "tools/dump_columns.h"

#include <algorithm>

namespace osao {

using namespace scan;

namespace {

int find_column(const std::vector<std::string>& names, const std::string& n) {
  const auto it = std::find(names.begin(), names.end(), n);
  return it == names.end() ? -1 : int(it - names.begin());
}

const char* const kPositionFamilies[4][3] = {
    {"x", "y", "z"}, {"xu", "yu", "zu"}, {"xs", "ys", "zs"}, {"xsu", "ysu", "zsu"}};

// The columns missing from the position family that came closest, for the message.
std::string missing_positions(const std::vector<std::string>& names) {
  int best = 0, best_n = -1;
  for (int f = 0; f < 4; ++f) {
    int n = 0;
    for (int a = 0; a < 3; ++a) n += find_column(names, kPositionFamilies[f][a]) >= 0;
    if (n > best_n) best = f, best_n = n;
  }
  std::string missing;
  for (int a = 0; a < 3; ++a) {
    if (find_column(names, kPositionFamilies[best][a]) < 0)
      missing += std::string(missing.empty() ? "" : " ") + kPositionFamilies[best][a];
  }
  return "expected position columns x y z (or xu yu zu, xs ys zs, xsu ysu zsu), missing " + missing;
}

}  // namespace

std::string assign_dump_columns(std::vector<std::string> names, const std::string& scalar_column,
                                DumpColumns& d) {
  int family = -1;
  for (int f = 0; f < 4 && family < 0; ++f) {
    bool all = true;
    for (int a = 0; a < 3; ++a) all = all && find_column(names, kPositionFamilies[f][a]) >= 0;
    if (all) family = f;
  }
  if (family < 0) return missing_positions(names);
  d.role.assign(names.size(), Column::ignore);
  for (int a = 0; a < 3; ++a)
    d.role[find_column(names, kPositionFamilies[family][a])] = Column(int(Column::px) + a);
  d.scaled = family >= 2;
  int k;
  if ((k = find_column(names, "id")) >= 0) d.role[k] = Column::id;
  if ((k = find_column(names, "type")) >= 0)
    d.role[k] = Column::type;
  else if ((k = find_column(names, "element")) >= 0)  // dump_modify element's names, no type
    d.role[k] = Column::element;
  d.has_radius = true;
  if ((k = find_column(names, "radius")) >= 0)
    d.role[k] = Column::radius;
  else if ((k = find_column(names, "diameter")) >= 0)
    d.role[k] = Column::diameter;
  else
    d.has_radius = false;
  // The `color_by` column: any column, positions and types included.
  d.scalar_at = scalar_column.empty() ? -1 : find_column(names, scalar_column);
  if (!scalar_column.empty() && d.scalar_at < 0)
    return "`color_by " + scalar_column + "` needs a column '" + scalar_column +
           "', and this dump has " + join(names) + "; dump it, or colour by one of those";
  d.names = std::move(names);
  return "";
}

DumpCell dump_cell(const Box& box) {
  DumpCell cell;
  cell.tilt = box.tilt;
  std::array<double, 3> lo = box.lo, hi = box.hi;
  const double xy = box.tilt[0], xz = box.tilt[1], yz = box.tilt[2];
  // The cell itself, from the bounding box (LAMMPS dump doc); no tilts, no change.
  lo[0] -= std::min({0.0, xy, xz, xy + xz});
  hi[0] -= std::max({0.0, xy, xz, xy + xz});
  lo[1] -= std::min(0.0, yz);
  hi[1] -= std::max(0.0, yz);
  cell.lo = lo;
  cell.lx = hi[0] - lo[0], cell.ly = hi[1] - lo[1], cell.lz = hi[2] - lo[2];
  return cell;
}

}  // namespace osao
