pnmpc_add_test(test_model
  SOURCES test_allocation.cpp test_dynamics.cpp test_integrator.cpp test_validation.cpp
          test_so3.cpp
          ${PNMPC_ALLOC_COUNTER})
