pnmpc_add_test(test_gtmr_ocp SOURCES test_gtmr_ocp.cpp)
