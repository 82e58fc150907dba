// Umbrella header: the generic core and the aerial layer (Eigen only, no OpenCV).
#pragma once

#include "pnmpc/control/controller.hpp"
#include "pnmpc/control/gtmr_ocp.hpp"
#include "pnmpc/core/integrator.hpp"
#include "pnmpc/core/rti.hpp"
#include "pnmpc/core/so3.hpp"
#include "pnmpc/core/sqp.hpp"
#include "pnmpc/model/actuator_limits.hpp"
#include "pnmpc/model/gtmr.hpp"
#include "pnmpc/model/presets.hpp"
#include "pnmpc/model/rotor.hpp"
#include "pnmpc/perception/camera.hpp"
#include "pnmpc/perception/feature_ekf.hpp"
#include "pnmpc/perception/feature_kinematics.hpp"
#include "pnmpc/perception/fov.hpp"
#include "pnmpc/perception/marker_covariance.hpp"
#include "pnmpc/perception/perception_terms.hpp"
