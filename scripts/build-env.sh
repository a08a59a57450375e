# Sourced by the build scripts: the compiler cache, keyed on paths relative to the checkout, so a
# second clone of the same commit (CI's clean clone) reuses the objects of the first. ccache
# is installed by scripts/setup.sh; without it the builds run uncached.
# QUADTUNE_LAUNCHER holds the CMake argument (empty without ccache).
QUADTUNE_LAUNCHER=()
if command -v ccache > /dev/null; then
  export CCACHE_BASEDIR="$PWD"   # absolute paths under the checkout are hashed relative to it
  export CCACHE_NOHASHDIR=1      # and the build directory's path is not hashed (debug builds)
  QUADTUNE_LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
