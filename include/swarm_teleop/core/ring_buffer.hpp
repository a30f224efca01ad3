// A fixed-capacity ring buffer of the newest values (no allocation after construction): the
// Safe Module's windows of setpoint arrivals and inter-arrival gaps.
//
// push() appends; when the buffer is full it drops the oldest value. newest(0) is the last
// pushed, oldest(0) the first still held; indices beyond size() are a programming error
// (checked with assert). Header-only.
#pragma once

#include <array>
#include <cassert>
#include <cstddef>

namespace swarm_teleop {
namespace core {

template <typename T, std::size_t Capacity>
class RingBuffer {
  static_assert(Capacity > 0, "RingBuffer needs a capacity");

 public:
  static constexpr std::size_t capacity() { return Capacity; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == Capacity; }
  void clear() { head_ = size_ = 0; }

  /// Appends v; a full buffer drops its oldest value first.
  void push(const T& v) {
    buf_[head_] = v;
    head_ = (head_ + 1) % Capacity;
    if (size_ < Capacity) ++size_;
  }
  /// Drops the oldest value (no-op when empty).
  void popOldest() {
    if (size_ > 0) --size_;
  }
  /// k-th newest (0 = the last pushed), k < size().
  const T& newest(std::size_t k) const {
    assert(k < size_);
    return buf_[(head_ + Capacity - 1 - k) % Capacity];
  }
  /// k-th oldest (0 = the first still held), k < size().
  const T& oldest(std::size_t k) const {
    assert(k < size_);
    return buf_[(head_ + Capacity - size_ + k) % Capacity];
  }

 private:
  std::array<T, Capacity> buf_{};
  std::size_t head_ = 0;  // where the next value goes
  std::size_t size_ = 0;
};

}  // namespace core
}  // namespace swarm_teleop
