/* Linked into every shared object of the portable FMU build (fmu/zig-toolchain.cmake).
 *
 * Destructors of static objects in a shared object are registered with
 * __cxa_atexit(..., &__dso_handle); GCC's crtbeginS.o runs them when the object is
 * unloaded, by calling __cxa_finalize(&__dso_handle) from .fini_array. zig links no
 * crtbegin: without this, an importer that unloads the FMU binary (dlclose) keeps
 * exit handlers pointing into unmapped code and crashes at exit. This object is the
 * first on the link line, so its .fini_array entry runs last, as crtbeginS's does. */
extern void __cxa_finalize(void *dso) __attribute__((weak));
extern void *__dso_handle;

__attribute__((destructor)) static void auvtrack_run_static_destructors(void) {
  if (__cxa_finalize) {
    __cxa_finalize(&__dso_handle);
  }
}
