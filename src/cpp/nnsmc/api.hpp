// What the shared library nnsmc_kernel exports: the classes and functions its headers declare and
// its units define carry NNSMC_API. The library is built with hidden visibility (CMakeLists.txt), so
// everything else (the Pinocchio and Eigen code the units compile inline, the units' own helpers)
// stays inside it. A declaration without it links inside the library but not from _core or a
// user's program ("undefined reference" at their link).
#pragma once

#if defined(_WIN32)
#define NNSMC_API
#else
#define NNSMC_API __attribute__((visibility("default")))
#endif
