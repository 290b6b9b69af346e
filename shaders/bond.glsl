// A half bond, as its visibility pass (bond.vert) and its shading (shade.frag) read it: a
// capped cylinder from its atom's centre to the bond's midpoint. The atoms are a sphere buffer
// of their own (five words, as struct Sphere packs them: the AO passes give each its factors);
// each half is six words: the far end, the radius, the atom's index and the colour (struct Bond).
layout(std430, binding = 6) readonly buffer BondAtoms { float bond_atoms[]; };
layout(std430, binding = 7) readonly buffer Bonds { float bonds[]; };

// Half bond i: its atom's index, its ends (world), radius and packed colour.
void bond_of(int i, out int atom, out vec3 a, out vec3 b, out float radius, out uint color) {
  atom = int(floatBitsToUint(bonds[6 * i + 4]));
  a = vec3(bond_atoms[5 * atom], bond_atoms[5 * atom + 1], bond_atoms[5 * atom + 2]);
  b = vec3(bonds[6 * i], bonds[6 * i + 1], bonds[6 * i + 2]);
  radius = bonds[6 * i + 3];
  color = floatBitsToUint(bonds[6 * i + 5]);
}
