if(PNMPC_SIM_NMPC)
  pnmpc_add_example(pnmpc-quad-controller SOURCES quad_controller.cpp LIBS pnmpc_controllers)
endif()
