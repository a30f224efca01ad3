// Small helpers shared by the core tests.
#pragma once

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {
namespace testing {

/// Expects f() to throw ParamError whose message names `key`.
template <typename F>
void expectParamError(F&& f, const std::string& key) {
  try {
    f();
    FAIL() << "no ParamError for " << key;
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  }
}

/// Uniform random vector in [-a, a]^3.
inline Vec3 randomVec3(std::mt19937& rng, double a) {
  std::uniform_real_distribution<double> u(-a, a);
  return Vec3(u(rng), u(rng), u(rng));
}

/// Uniform random unit vector (a normal sample, normalised).
inline Vec3 randomUnit(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v;
  do { v = Vec3(n(rng), n(rng), n(rng)); } while (v.norm() < 1e-3);
  return v.normalized();
}

}  // namespace testing
}  // namespace core
}  // namespace swarm_teleop
