if(PNMPC_SIM_NMPC)
  pnmpc_add_example(pnmpc-hexa-controller SOURCES hexa_controller.cpp LIBS pnmpc_controllers)
endif()
