// Umbrella header: the generic core and the aerial layer (Eigen only, no OpenCV).
#pragma once

#include "pnmpc/core/integrator.hpp"
#include "pnmpc/core/so3.hpp"
#include "pnmpc/model/actuator_limits.hpp"
#include "pnmpc/model/gtmr.hpp"
#include "pnmpc/model/presets.hpp"
#include "pnmpc/model/rotor.hpp"
