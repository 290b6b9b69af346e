"""fix osao in LAMMPS's Python module (python3-lammps).

    import osao.lammps            # before the first lammps(): every LAMMPS made after it
    from lammps import lammps     # knows fix osao, also after `clear`
    L = lammps()
    L.file("in.melt")             # with `fix viz all osao 100 frames/melt.*.png` in it

The fix is the one osao-lammps has (docs/lammps.md); under `mpirun -n 2 python3 run.py`,
`lammps(comm=MPI.COMM_WORLD)` (mpi4py) works as for any LAMMPS.

How: this LAMMPS has no PLUGIN package and no exceptions (an unknown style ends the process),
and `clear` rebuilds the style map. LAMMPS::create() builds that map, and liblammps calls it
through its PLT; importing this module loads a library with its own LAMMPS::create() into the
process's global scope ahead of liblammps, which runs the library's and adds the style. That
works only if liblammps is not loaded yet: otherwise enable(L) adds the style to one LAMMPS
until its next `clear`, with a warning.
"""

import ctypes
import os
import warnings

from . import Error


class LammpsError(Error, RuntimeError):
    """osao.lammps cannot give this LAMMPS fix osao (another liblammps, or none)."""


_here = os.path.dirname(os.path.abspath(__file__))
_style_path = os.path.join(_here, "_lammps_style.so")
if not os.path.exists(_style_path):
    raise ImportError(f"osao.lammps: {_style_path} is missing: osao was built without LAMMPS "
                      "(Debian package liblammps-dev; rebuild osao after installing it)")


def _loaded(soname):
    try:
        ctypes.CDLL(soname, mode=ctypes.RTLD_GLOBAL | os.RTLD_NOLOAD)
        return True
    except OSError:
        return False


# Whether a LAMMPS could have been built before create() was ours: then it is liblammps's.
_late = _loaded("liblammps.so.0") or _loaded("liblammps.so")
_style = ctypes.CDLL(_style_path, mode=ctypes.RTLD_GLOBAL)
_style.osao_lammps_creates_seen.restype = ctypes.c_int
_style.osao_lammps_has_style.restype = ctypes.c_int
_style.osao_lammps_has_style.argtypes = [ctypes.c_void_p]
_style.osao_lammps_add_style.argtypes = [ctypes.c_void_p]


def _address(lib, name):
    return ctypes.cast(getattr(lib, name), ctypes.c_void_p).value


def enable(lmp):
    """Makes sure `lmp` (a lammps.lammps) knows fix osao; returns lmp.

    Raises LammpsError where it cannot: a LAMMPS from another liblammps than osao was built
    for (a LAMMPS of your own build: use `plugin load osaoplugin.so` there, docs/lammps.md)."""
    handle = getattr(lmp, "lmp", None)
    lib = getattr(lmp, "lib", None)
    if handle is None or lib is None or not getattr(handle, "value", None):
        raise LammpsError("osao.lammps.enable: expected an open lammps.lammps object, got "
                          f"{type(lmp).__name__}")
    if _address(lib, "lammps_open") != _address(_style, "lammps_open"):
        raise LammpsError(
            "osao.lammps: this lammps module runs another liblammps than the one osao was built "
            f"for (its lammps_open is not the one {_style_path} links); build osao against that "
            "LAMMPS, or load osaoplugin.so with `plugin load` in a LAMMPS that has PLUGIN")
    if not _style.osao_lammps_has_style(handle):
        _style.osao_lammps_add_style(handle)
        warnings.warn(
            "osao.lammps was imported after liblammps was loaded: fix osao is known to this "
            "LAMMPS until its next `clear`. Import osao.lammps before the first lammps() to keep "
            "it across clear", RuntimeWarning, stacklevel=2)
    return lmp


def survives_clear():
    """True if every LAMMPS made from now on knows fix osao, also after `clear`."""
    return not _late or _style.osao_lammps_creates_seen() > 0
