# pnmpc-sim: the closed-loop simulator tool, and pnmpc_sim_dispatch, the library of compiled
# controller configurations it (and tests/sim) dispatch to at run time.
find_package(yaml-cpp QUIET)
find_package(nlohmann_json 3 QUIET)
if(NOT TARGET pnmpc_vision OR NOT yaml-cpp_FOUND OR NOT nlohmann_json_FOUND)
  message(STATUS "pnmpc-sim: not built (needs PNMPC_WITH_VISION, yaml-cpp and nlohmann_json)")
  return()
endif()

# The compiled configurations (DESIGN.md "Contracts"). Each is one translation unit.
set(PNMPC_SIM_ROTORS 4 6 8 CACHE STRING "Rotor counts pnmpc-sim is compiled for")
set(PNMPC_SIM_PAIRS 1 2 3 CACHE STRING "Camera-feature pair counts pnmpc-sim is compiled for")
set(PNMPC_SIM_HORIZONS 10 20 CACHE STRING "Horizons pnmpc-sim is compiled for")
option(PNMPC_SIM_MOTOR_RATES
       "Also compile every configuration with thrust-dependent (motor model) rate bounds" OFF)
set(rates false)
if(PNMPC_SIM_MOTOR_RATES)
  list(APPEND rates true)
endif()

set(have_controller OFF)
if(EXISTS ${PROJECT_SOURCE_DIR}/include/pnmpc/control/controller.hpp
   AND EXISTS ${PROJECT_SOURCE_DIR}/include/pnmpc/core/rti.hpp)
  set(have_controller ON)
endif()
option(PNMPC_SIM_NMPC "Compile the NMPC configurations into pnmpc-sim; build the quad and hexa examples"
       ${have_controller})

# PNMPC_SIM_CONFIGS, when set, replaces the product of the three lists above by the listed
# configurations rotors,pairs,horizon[,rates] (the test command compiles only what it runs).
set(PNMPC_SIM_CONFIGS "" CACHE STRING
    "Explicit pnmpc-sim configurations rotors,pairs,horizon[,rates]; empty: the product of the lists")
set(configs "")
if(PNMPC_SIM_CONFIGS)
  foreach(cfg IN LISTS PNMPC_SIM_CONFIGS)
    pnmpc_parse_controller_config(PNMPC_SIM_CONFIGS "${cfg}" R P H SB)
    list(APPEND configs "${R},${P},${H},${SB}")
  endforeach()
else()
  foreach(R IN LISTS PNMPC_SIM_ROTORS)
    foreach(P IN LISTS PNMPC_SIM_PAIRS)
      foreach(H IN LISTS PNMPC_SIM_HORIZONS)
        foreach(SB IN LISTS rates)
          list(APPEND configs "${R},${P},${H},${SB}")
        endforeach()
      endforeach()
    endforeach()
  endforeach()
endif()

set(decls "")
set(entries "")
set(generated "")
if(PNMPC_SIM_NMPC)
  foreach(cfg IN LISTS configs)
    string(REPLACE "," ";" parts "${cfg}")
    list(GET parts 0 R)
    list(GET parts 1 P)
    list(GET parts 2 H)
    list(GET parts 3 SB)
    if(SB)
      set(S rates)
    else()
      set(S const)
    endif()
    set(file ${CMAKE_CURRENT_BINARY_DIR}/controller_${R}_${P}_${H}_${S}.cpp)
    configure_file(controller_config.cpp.in ${file} @ONLY)
    list(APPEND generated ${file})
    string(APPEND decls
           "std::unique_ptr<ControllerHandle> makeController_${R}_${P}_${H}_${S}(const Scenario&);\n")
    string(APPEND entries "    {${R}, ${P}, ${H}, ${SB}, &makeController_${R}_${P}_${H}_${S}},\n")
  endforeach()
else()
  message(STATUS "pnmpc-sim: PNMPC_SIM_NMPC is off: baseline controller only")
endif()
set(PNMPC_SIM_DECLARATIONS "${decls}")
set(PNMPC_SIM_ENTRIES "${entries}")
if(PNMPC_SIM_CONFIGS)
  set(text "")
  foreach(cfg IN LISTS configs)
    string(REPLACE "," ", " c "${cfg}")
    list(APPEND text "(${c})")
  endforeach()
  string(REPLACE ";" ", " text "${text}")
  set(PNMPC_SIM_SUPPORTED_TEXT "(rotors, pairs, horizon, state_dependent_rates) in {${text}}")
else()
  string(REPLACE ";" ", " r "${PNMPC_SIM_ROTORS}")
  string(REPLACE ";" ", " p "${PNMPC_SIM_PAIRS}")
  string(REPLACE ";" ", " h "${PNMPC_SIM_HORIZONS}")
  string(REPLACE ";" ", " b "${rates}")
  set(PNMPC_SIM_SUPPORTED_TEXT
      "rotors {${r}} x pairs {${p}} x horizon {${h}}, state_dependent_rates {${b}}")
endif()
configure_file(controller_registry.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/controller_registry.cpp @ONLY)

add_library(pnmpc_sim_dispatch STATIC ${CMAKE_CURRENT_BINARY_DIR}/controller_registry.cpp
                                      simulate.cpp ${generated})
target_include_directories(pnmpc_sim_dispatch PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pnmpc_sim_dispatch PUBLIC pnmpc::vision pnmpc_controllers yaml-cpp
                                                nlohmann_json::nlohmann_json
                                         PRIVATE pnmpc_dev_flags)

pnmpc_add_example(pnmpc-sim SOURCES pnmpc_sim.cpp LIBS pnmpc_sim_dispatch)
target_compile_definitions(pnmpc-sim PRIVATE PNMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
