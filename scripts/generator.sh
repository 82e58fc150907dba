# Sourced by the build scripts: pnmpc_generator DIR sets the array `generator` to the CMake
# generator options for build folder DIR: Ninja for a new folder (it schedules every unit of the
# build at once; CMake's Makefiles start a target's units only once the libraries it links are
# built), nothing for an existing one (CMake keeps the generator a folder was made with).
pnmpc_generator() {
  generator=()
  if [ ! -f "$1/CMakeCache.txt" ] && command -v ninja >/dev/null; then
    generator=(-G Ninja)
  fi
}
