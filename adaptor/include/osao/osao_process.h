/* osao: what a program's main may call before anything else, MPI_Init included. */
#ifndef OSAO_PROCESS_H
#define OSAO_PROCESS_H

#include <osao/osao.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Starts the program again, the same arguments and environment, with glibc's huge pages for
 * malloc'd memory (GLIBC_TUNABLES=glibc.malloc.hugetlb=1), unless GLIBC_TUNABLES is set already;
 * returns only then, or where the restart fails (the program goes on as it is). Why: Mesa's
 * llvmpipe renders into memory it mallocs, and glibc asks the kernel for huge pages for such
 * memory only when the tunable is set as the process starts; on 4 KiB pages llvmpipe draws and
 * reads back several times slower (bench/RESULTS.md). osao-render, osao-imd and osao-lammps call
 * it; a program that cannot restart (a Python interpreter, a code with its own main) gets the
 * same by setting the variable before it starts, and osao's log says so when it is missing. */
OSAO_API void osao_restart_with_huge_pages(char** argv);

#ifdef __cplusplus
}
#endif

#endif
