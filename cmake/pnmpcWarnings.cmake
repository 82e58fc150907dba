# Warning, optimisation and sanitizer flags for pnmpc's own tests, benchmarks and examples.
# They are never put on the exported INTERFACE targets: a consumer chooses its own flags.
add_library(pnmpc_dev_flags INTERFACE)
target_compile_options(pnmpc_dev_flags INTERFACE -Wall -Wextra -Wpedantic)
# GCC 12 reports (maybe-)uninitialized, array-bounds and stringop-overread inside its own
# AVX-512 intrinsics when Eigen 3.4's packet kernels for small fixed sizes are inlined with
# -march=native, on branches that never run (GCC bugs 105593, 106199). They are not in our code;
# the sanitizer build checks what they would have.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(pnmpc_dev_flags INTERFACE -Wno-maybe-uninitialized -Wno-uninitialized
                         -Wno-array-bounds -Wno-stringop-overread -Wno-stringop-overflow)
endif()
if(PNMPC_WERROR)
  target_compile_options(pnmpc_dev_flags INTERFACE -Werror)
endif()
if(PNMPC_NATIVE)
  target_compile_options(pnmpc_dev_flags INTERFACE -march=native)
endif()
# PNMPC_SANITIZE: AddressSanitizer (with leak detection) and UndefinedBehaviorSanitizer, every
# UB report fatal; -O1 (after the build type's flags, so it wins) and line tables for usable
# reports (full debug information doubles the compile time and adds nothing to a report).
if(PNMPC_SANITIZE)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    set(pnmpc_debug_level -gline-tables-only)
  else()
    set(pnmpc_debug_level -g1)
  endif()
  target_compile_options(pnmpc_dev_flags INTERFACE -fsanitize=address,undefined
                         -fno-sanitize-recover=undefined -fno-omit-frame-pointer -O1
                         ${pnmpc_debug_level})
  target_link_options(pnmpc_dev_flags INTERFACE -fsanitize=address,undefined)
endif()

# pnmpc_add_subdirs(<dir>...): add each listed subdirectory that has a CMakeLists.txt, so that
# each area (model, qp, perception, ...) owns its own list of targets.
function(pnmpc_add_subdirs)
  foreach(dir ${ARGN})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
      add_subdirectory(${dir})
    endif()
  endforeach()
endfunction()
