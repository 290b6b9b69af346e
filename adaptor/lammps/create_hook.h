/* fix osao in a LAMMPS without the PLUGIN package: the style goes into the fix style map each
 * time LAMMPS builds one, at start and again at every `clear` (which throws the old map away).
 *
 * LAMMPS::create() builds that map. Debian's liblammps calls it through its PLT, so a
 * definition found first in the process's global scope takes those calls (ELF interposition):
 * create_hook.cpp's runs the library's own create() and adds the style. It is found first when
 * it is in the program (osao-lammps) or in a library loaded with RTLD_GLOBAL before liblammps
 * (osao.lammps in Python). A LAMMPS linked with -Bsymbolic-functions (or LTO) calls its own
 * directly: then only add_style() helps, until the next `clear`. */
#ifndef OSAO_LAMMPS_CREATE_HOOK_H
#define OSAO_LAMMPS_CREATE_HOOK_H

namespace LAMMPS_NS {
class LAMMPS;
}

namespace osao_lammps {
// Adds fix osao to this LAMMPS's style map now; it lasts until the next `clear`.
void add_style(LAMMPS_NS::LAMMPS *lmp);
// Whether this LAMMPS's style map has fix osao.
bool has_style(LAMMPS_NS::LAMMPS *lmp);
// How many LAMMPS::create() calls came to create_hook.cpp's definition (0: liblammps's own
// calls bypass it, and `clear` forgets the style).
int creates_seen();
}    // namespace osao_lammps

#endif
