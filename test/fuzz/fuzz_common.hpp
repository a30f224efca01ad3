// Shared by the fuzz harnesses (test/fuzz/, docs/reliability.md "Fuzzing"): a bounded reader of
// the fuzzer's bytes and the invariant check. Each harness is one function
//   extern "C" int fuzz_<name>(const std::uint8_t* data, std::size_t size);
// called by libFuzzer's LLVMFuzzerTestOneInput (make fuzz, clang-14, -DSWARM_FUZZ_ENTRY) and by
// test_fuzz_corpus (gtest, make test) for every file of test/fuzz/corpus/<name>/.
// An invariant broken by any input aborts (__builtin_trap): a finding in both builds.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

namespace swarm_teleop {
namespace fuzz {

/// Consumes the input front to back; past the end every read returns zeros.
class Bytes {
 public:
  Bytes(const std::uint8_t* d, std::size_t n) : d_(d), n_(n) {}
  template <typename T>
  T take() {
    T v{};
    const std::size_t k = sizeof(T) < n_ - i_ ? sizeof(T) : n_ - i_;
    if (k > 0) std::memcpy(&v, d_ + i_, k);
    i_ += k;
    return v;
  }
  double number() { return take<double>(); }  ///< any bit pattern: NaN, Inf, subnormal, huge
  std::size_t remaining() const { return n_ - i_; }
  const std::uint8_t* rest() const { return d_ + i_; }

 private:
  const std::uint8_t* d_;
  std::size_t n_;
  std::size_t i_ = 0;
};

/// The invariant of every validating decoder: what it accepts is finite.
inline void require(bool ok) {
  if (!ok) __builtin_trap();
}
template <typename V>
void requireFinite(const V& v) {
  for (int k = 0; k < v.size(); ++k) require(std::isfinite(v(k)));
}

}  // namespace fuzz
}  // namespace swarm_teleop
