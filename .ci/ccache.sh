# Sourced by .ci/test and .ci/sundials7: a compiler cache shared by their Release builds,
# so that the SUNDIALS 7 stage recompiles only what includes SUNDIALS (the integrator) and
# what it has not built before (the Python module), not the tests, the rest of the library
# and the FMUs. A no-op without ccache.
#
# The cache hits only for the same compiler command: the same compiler name (CXX=g++, the
# name scikit-build-core picks for the wheels too), paths made relative to the checkout
# (CCACHE_BASEDIR) and build directories at the same depth (build/ci/<name>), whose own
# path is left out of the hash (CCACHE_NOHASHDIR).
CI_CCACHE_ARGS=()        # for cmake
CI_CCACHE_WHEEL_ARGS=()  # for pip wheel (scikit-build-core)
if command -v ccache >/dev/null 2>&1; then
  export CCACHE_DIR="$PWD/build/ci/ccache" CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1
  export CC=gcc CXX=g++
  CI_CCACHE_ARGS=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  CI_CCACHE_WHEEL_ARGS=(-C cmake.define.CMAKE_C_COMPILER_LAUNCHER=ccache
                        -C cmake.define.CMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
