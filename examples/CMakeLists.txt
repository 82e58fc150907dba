# pnmpc_add_example(<name> SOURCES <src>... [LIBS <lib>...])
function(pnmpc_add_example name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE pnmpc::core pnmpc_dev_flags pnmpc_qp_prebuilt ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE PNMPC_SHARED_DIR="${PNMPC_SHARED_DIR}")
endfunction()

pnmpc_add_subdirs(model qp sim quad hexa)
