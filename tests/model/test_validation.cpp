#include <gtest/gtest.h>

#include <string>

#include "pnmpc/model/presets.hpp"

namespace pnmpc {
namespace {

// Constructs the model and returns the exception message ("" if it did not throw).
template <int N>
std::string constructionError(const GtmrParameters& p) {
  try {
    Gtmr<N> model(p);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Validation, NonPositiveMassNamesTheField) {
  GtmrParameters p = presets::quadrotorX();
  p.mass = 0.0;
  EXPECT_NE(constructionError<4>(p).find("mass"), std::string::npos);
  p.mass = -1.0;
  EXPECT_NE(constructionError<4>(p).find("mass"), std::string::npos);
}

TEST(Validation, InertiaNotPositiveDefiniteNamesTheField) {
  GtmrParameters p = presets::quadrotorX();
  p.inertia(2, 2) = -0.01;
  EXPECT_NE(constructionError<4>(p).find("inertia"), std::string::npos);
  p = presets::quadrotorX();
  p.inertia << 0.01, 0.02, 0, 0.02, 0.01, 0, 0, 0, 0.02;  // symmetric, indefinite
  EXPECT_NE(constructionError<4>(p).find("inertia"), std::string::npos);
  p = presets::quadrotorX();
  p.inertia(0, 1) = 0.005;  // not symmetric
  EXPECT_NE(constructionError<4>(p).find("inertia"), std::string::npos);
}

TEST(Validation, RankDeficientFullyActuatedGeometryNamesTheField) {
  GtmrParameters p = presets::tiltedHexarotor();
  for (auto& r : p.rotors) r.alpha = 0.0;  // collinear: rank 4
  const std::string msg = constructionError<6>(p);
  EXPECT_NE(msg.find("fully_actuated"), std::string::npos) << msg;
  EXPECT_NE(msg.find("rank 4"), std::string::npos) << msg;
}

TEST(Validation, ThrustBoundsWithMinAboveMaxNameTheField) {
  GtmrParameters p = presets::quadrotorX();
  p.limits.gamma_min[2] = 8.0;
  const std::string msg = constructionError<4>(p);
  EXPECT_NE(msg.find("gamma_min[2]"), std::string::npos) << msg;
}

TEST(Validation, FewerThanFourRotorsNamesTheField) {
  GtmrParameters p = presets::quadrotorX();
  p.rotors.pop_back();
  const std::string msg = constructionError<4>(p);
  EXPECT_NE(msg.find("rotors"), std::string::npos) << msg;
  EXPECT_NE(msg.find("at least 4"), std::string::npos) << msg;
}

TEST(Validation, RotorCountMustMatchTheCompiledSize) {
  EXPECT_NE(constructionError<6>(presets::quadrotorX()).find("compiled for 6"), std::string::npos);
}

TEST(Validation, MotorModelFieldsAreChecked) {
  GtmrParameters p = presets::quadrotorXMotorLimited();
  EXPECT_EQ(constructionError<4>(p), "");
  p.limits.motors[1].rotor_inertia = 0.0;
  EXPECT_NE(constructionError<4>(p).find("motors[1].rotor_inertia"), std::string::npos);
}

TEST(Validation, PresetsAreValid) {
  EXPECT_EQ(constructionError<4>(presets::quadrotorX()), "");
  EXPECT_EQ(constructionError<6>(presets::tiltedHexarotor()), "");
}

TEST(ActuatorLimits, MotorRateBoundDerivativesMatchCentralDifferences) {
  const GtmrParameters p = presets::quadrotorXMotorLimited();
  for (double g : {0.5, 2.0, 3.2, 6.0}) {
    double lo, hi, dlo, dhi, lop, hip, lom, him, d1, d2;
    p.limits.rateBounds(0, g, lo, hi, dlo, dhi);
    p.limits.rateBounds(0, g + 1e-6, lop, hip, d1, d2);
    p.limits.rateBounds(0, g - 1e-6, lom, him, d1, d2);
    EXPECT_NEAR(dlo, (lop - lom) / 2e-6, 1e-6 * std::max(1.0, std::abs(dlo)));
    EXPECT_NEAR(dhi, (hip - him) / 2e-6, 1e-6 * std::max(1.0, std::abs(dhi)));
    EXPECT_LT(lo, hi);
  }
}

}  // namespace
}  // namespace pnmpc
