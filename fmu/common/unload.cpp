/// @file unload.cpp
/// Returns the heap the statically linked libstdc++ holds when the binary is unloaded.
///
/// The FMU binaries carry their own copy of libstdc++ (-static-libstdc++). Its exception
/// handling keeps an emergency pool (eh_alloc.cc: about 72 kB, malloc'ed when the
/// library's static initializers run, so that exceptions can still be thrown when malloc
/// fails) and never frees it: in a program that is no loss, but an importer that loads
/// and unloads an FMU binary (dlopen/dlclose, e.g. fmpy per simulation) lost those
/// 72 kB per load. libstdc++ provides __gnu_cxx::__freeres() (for memory checkers) to
/// free that pool; this destructor calls it when the binary is unloaded (or the process
/// exits). Nothing in the binary runs after it that could need the pool, and with the
/// pool gone an exception thrown while malloc fails only terminates, as it would with
/// the pool exhausted.
///
/// Only built into the FMU binaries (AUVTRACK_FMU_STATIC_LIBSTDCXX): with a shared
/// libstdc++ the pool belongs to the whole process and must not be freed by us.

#if defined(AUVTRACK_FMU_STATIC_LIBSTDCXX)
#include <cstddef>  // defines __GLIBCXX__ with libstdc++

#if defined(__GLIBCXX__)
namespace __gnu_cxx {
void __freeres() noexcept;  // libstdc++ (eh_alloc.cc); not declared in a public header
}

namespace {
__attribute__((destructor)) void release_libstdcxx_emergency_pool() { __gnu_cxx::__freeres(); }
}  // namespace
#endif
#endif
