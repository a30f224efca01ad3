// Standard normal variates N(0, 1) by the ziggurat method: G. Marsaglia and W. W. Tsang, "The
// Ziggurat Method for Generating Random Variables", J. Stat. Software 5(8), 2000, with 256
// layers, in the form of J. A. Doornik, "An Improved Ziggurat Method to Generate Normal Random
// Samples", 2005: the layer index and the uniform come from disjoint bits of one 64-bit draw.
//
// The sensor and wind models draw their noise here. Against std::normal_distribution (the
// Marsaglia polar method in libstdc++: on average 1.27 engine draws, a log and a sqrt per
// variate) it needs one 64-bit engine draw and one multiply-compare for 98.5 % of draws.
// Its sequence is defined by this file alone, not by the standard library's implementation, so
// the same seed gives the same noise with any compiler and library; run to run it is
// byte-identical (the tables are computed once, deterministically, with the C library's exp,
// log and sqrt).
//
// The 256 layers have equal area v = 0.00492867323399; the base layer is the rectangle
// [0, r] x [0, f(r)] plus the tail x > r = 3.6541528853610088, f(x) = exp(-x^2 / 2)
// (unnormalised). Layer boundaries x_1 = r > x_2 > ... > x_256 = 0, x_0 = v / f(r).
// A draw picks a layer i and a signed uniform u in [-1, 1): |u| x_i below x_{i+1} lies in the
// layer's core and is accepted at once; otherwise a wedge test against f, or (base layer) a draw
// from the tail by Marsaglia's 1964 method.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

namespace swarm_teleop {
namespace sim {

class ZigguratNormal {
 public:
  /// Layer boundaries x_i (i = 0..256) and core ratios x_{i+1} / x_i (i = 0..255).
  struct Tables {
    std::array<double, 257> x;
    std::array<double, 256> ratio;
  };
  static constexpr double kR = 3.6541528853610088;  ///< start of the tail
  static constexpr double kV = 0.00492867323399;    ///< area of each layer

  /// The tables, computed once on first use (thread-safe).
  static const Tables& tables();

  ZigguratNormal() : t_(&tables()) {}

  /// One N(0, 1) variate. Engine: a 64-bit uniform random bit generator (e.g. std::mt19937_64).
  template <class Engine>
  double operator()(Engine& rng) {
    static_assert(Engine::min() == 0 && Engine::max() == ~std::uint64_t{0},
                  "ZigguratNormal needs a full 64-bit engine");
    for (;;) {
      const std::uint64_t bits = rng();
      const unsigned i = static_cast<unsigned>(bits & 0xFFu);                 // low 8 bits: layer
      const double u = static_cast<double>(bits >> 11) * 0x1.0p-52 - 1.0;    // top 53: [-1, 1)
      if (std::abs(u) < t_->ratio[i]) return u * t_->x[i];                     // the core
      if (i == 0) return tail(rng, u < 0.0);
      // The wedge between x_{i+1} and x_i: accept if a uniform height lies below f(x).
      const double x = u * t_->x[i];
      const double f0 = std::exp(-0.5 * (t_->x[i] * t_->x[i] - x * x));
      const double f1 = std::exp(-0.5 * (t_->x[i + 1] * t_->x[i + 1] - x * x));
      if (f1 + uniform01(rng) * (f0 - f1) < 1.0) return x;
    }
  }

 private:
  template <class Engine>
  static double uniform01(Engine& rng) {  // [0, 1), 53 bits
    return static_cast<double>(rng() >> 11) * 0x1.0p-53;
  }
  template <class Engine>
  static double uniform01Open0(Engine& rng) {  // (0, 1], 53 bits: safe for log
    return static_cast<double>((rng() >> 11) + 1) * 0x1.0p-53;
  }
  // Marsaglia (1964): x > r from the tail, by rejection from an exponential.
  template <class Engine>
  static double tail(Engine& rng, bool negative) {
    double x, y;
    do {
      x = std::log(uniform01Open0(rng)) / kR;  // <= 0
      y = std::log(uniform01Open0(rng));
    } while (-2.0 * y < x * x);
    return negative ? x - kR : kR - x;
  }

  const Tables* t_;  // a pointer, so that the models holding a generator stay copyable
};

}  // namespace sim
}  // namespace swarm_teleop
