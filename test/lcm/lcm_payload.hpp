// Shared by the tests of the bridge's units (test/lcm): a message encoded as LCM would hand it
// to a handler (lcm::ReceiveBuffer over its bytes), without a bus.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <utility>
#include <vector>

namespace swarm_teleop {
namespace test {

struct LcmPayload {
  std::vector<std::uint8_t> bytes;
  lcm::ReceiveBuffer rb{};

  /// `bytes` as received (e.g. garbage, for the malformed path).
  explicit LcmPayload(std::vector<std::uint8_t> raw) : bytes(std::move(raw)) { point(); }
  template <typename Msg>
  static LcmPayload of(const Msg& m) {
    std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
    m.encode(b.data(), 0, static_cast<int>(b.size()));
    return LcmPayload(std::move(b));
  }
  LcmPayload(const LcmPayload& o) : bytes(o.bytes) { point(); }
  const lcm::ReceiveBuffer* get() const { return &rb; }

 private:
  void point() {
    rb.data = bytes.data();
    rb.data_size = static_cast<std::uint32_t>(bytes.size());
    rb.recv_utime = 0;
  }
};

}  // namespace test
}  // namespace swarm_teleop
