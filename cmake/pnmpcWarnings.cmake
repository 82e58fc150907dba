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
# UBSan's checks are all on except five whose cost is out of proportion to what they add here
# (measured on a controller configuration, clang 14 -O1: 63 CPU-s with every check, 40 without
# these five, 33 with ASan alone): null and object-size (a null or out-of-object access is
# reported by ASan), alignment (a misaligned Eigen packet load faults, which ASan reports),
# pointer-overflow (no pointer arithmetic near the ends of the address space here) and vptr (the
# one polymorphic type, the simulator's controller handle, lives in a unique_ptr: a call on a
# dead one is a use-after-free for ASan). Each of the five costs ~10 % of the compile time.
# PNMPC_SANITIZE_ALL_UB=ON turns them on as well.
option(PNMPC_SANITIZE_ALL_UB "With PNMPC_SANITIZE: every UBSan check" OFF)
if(PNMPC_SANITIZE)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    set(pnmpc_debug_level -gline-tables-only)
  else()
    set(pnmpc_debug_level -g1)
  endif()
  set(pnmpc_ub_skip)
  if(NOT PNMPC_SANITIZE_ALL_UB)
    set(pnmpc_ub_skip -fno-sanitize=null,object-size,alignment,pointer-overflow,vptr)
  endif()
  target_compile_options(pnmpc_dev_flags INTERFACE -fsanitize=address,undefined ${pnmpc_ub_skip}
                         -fno-sanitize-recover=undefined -fno-omit-frame-pointer -O1
                         ${pnmpc_debug_level})
  target_link_options(pnmpc_dev_flags INTERFACE -fsanitize=address,undefined ${pnmpc_ub_skip})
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
