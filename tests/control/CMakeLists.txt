pnmpc_add_test(test_gtmr_ocp SOURCES test_gtmr_ocp.cpp)
pnmpc_add_test(test_closed_loop SOURCES test_closed_loop.cpp ${PNMPC_ALLOC_COUNTER}
               LIBS pnmpc_controllers)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
pnmpc_add_test(test_gtmr_sqp_ipopt SOURCES test_gtmr_sqp_ipopt.cpp LIBS PkgConfig::IPOPT)
pnmpc_add_test(test_bad_input SOURCES test_bad_input.cpp LIBS pnmpc_controllers)
