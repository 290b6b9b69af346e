/* The plugin interface of LAMMPS's PLUGIN package, as its developer guide documents it
 * (docs.lammps.org, "Writing plugins"): Debian's LAMMPS ships no lammpsplugin.h, so the
 * tests build osaoplugin.so against this declaration and load it with plugin_host.cpp.
 * A LAMMPS that has the header is built against its own (adaptor/lammps/CMakeLists.txt). */
#ifndef OSAO_TEST_LAMMPSPLUGIN_H
#define OSAO_TEST_LAMMPSPLUGIN_H

#ifdef __cplusplus
extern "C" {
#endif

typedef void*(lammpsplugin_factory1)(void*);
typedef void*(lammpsplugin_factory2)(void*, int, char**);

typedef struct {
  const char* version;  // the LAMMPS version the plugin was built for
  const char* style;    // "pair", "fix", "compute", "command", ...
  const char* name;     // the style's name
  const char* info;
  const char* author;
  union {
    lammpsplugin_factory1* v1;  // styles whose constructor takes (LAMMPS *)
    lammpsplugin_factory2* v2;  // styles whose constructor takes (LAMMPS *, narg, arg)
  } creator;
  void* handle;  // dlopen's handle
} lammpsplugin_t;

typedef void (*lammpsplugin_regfunc)(lammpsplugin_t*, void*);
typedef void (*lammpsplugin_initfunc)(void*, void*, void*);

#ifdef __cplusplus
}
#endif

#endif
