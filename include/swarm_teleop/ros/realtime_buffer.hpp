// "Newest value" hand-over from non-real-time writers (ROS callbacks) to ONE real-time
// reader (the PeriodicLoop body): docs/realtime.md, "callbacks only store the newest
// message (realtime_tools' RealtimeBuffer pattern: non-RT writers, RT reader that never
// waits)".
//
// Choice: a lock-free TRIPLE BUFFER, not a seqlock and not a try_lock buffer.
//   - A seqlock re-reads until it gets a consistent copy: the reader may retry (wait) under
//     a fast writer, and copying a non-trivially-copyable T (a ROS message holding a
//     std::vector) while it is being written is undefined behaviour.
//   - realtime_tools' try_lock buffer makes the reader fall back to an older value when the
//     lock is contended and makes the writer spin until the reader has consumed.
//   - The triple buffer has three slots: the writer fills its private "back" slot, then
//     atomically swaps it with the shared "middle" slot and marks it fresh; the reader, if
//     the middle slot is fresh, swaps it with its private "front" slot. Each side does one
//     atomic exchange: both are wait-free, nobody ever copies a slot the other side is
//     touching, any copy-assignable T works and the reader never allocates or copies (it
//     gets a pointer to its front slot).
// Writers: the triple buffer needs a single producer at a time. write() serialises
//   concurrent writers (several AsyncSpinner threads) with a writer-side mutex that the
//   reader never touches, so writers can block each other but never the reader.
// Reader: exactly one thread calls readNewest()/hasNewData(). The returned pointer is valid
//   until that thread's next readNewest() call.
//
// Units: receive_time is the ROS time (ros::Time::now(), wall or simulated) at which the
//   writer stored the value; seq counts writes from 1 (0 = never written).
#pragma once

#include <ros/time.h>

#include <atomic>
#include <cstdint>
#include <mutex>
#include <utility>

namespace swarm_teleop {
namespace ros_util {

template <typename T>
class RealtimeBuffer {
 public:
  struct Sample {
    T value{};
    ros::Time receive_time;  ///< ROS time of write()
    std::uint64_t seq = 0;   ///< 1 for the first write, +1 per write; 0 = no value yet
  };

  RealtimeBuffer() = default;
  RealtimeBuffer(const RealtimeBuffer&) = delete;
  RealtimeBuffer& operator=(const RealtimeBuffer&) = delete;

  /// Non-RT side. Stores a copy of value stamped with receive_time. Never blocks the reader.
  void write(const T& value, const ros::Time& receive_time) {
    std::lock_guard<std::mutex> lk(writer_mutex_);
    Sample& s = slots_[back_];
    s.value = value;
    s.receive_time = receive_time;
    s.seq = ++writes_;
    publishBack();
  }
  /// Move overload (avoids a copy of large messages in the callback).
  void write(T&& value, const ros::Time& receive_time) {
    std::lock_guard<std::mutex> lk(writer_mutex_);
    Sample& s = slots_[back_];
    s.value = std::move(value);
    s.receive_time = receive_time;
    s.seq = ++writes_;
    publishBack();
  }
  /// write(value, ros::Time::now()). Needs an initialised ROS time (ros::init or
  /// ros::Time::init()).
  void writeNow(const T& value) { write(value, ros::Time::now()); }

  /// RT side, wait-free. The newest sample written so far, or nullptr if none yet.
  /// Calling it again without a new write returns the same sample (same seq).
  const Sample* readNewest() {
    if (middle_.load(std::memory_order_relaxed) & kFresh) {
      // acq_rel: acquire the writer's slot contents, release our reads of the old front slot
      // before the writer may reuse it.
      front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kIndexMask;
    }
    const Sample& s = slots_[front_];
    return s.seq == 0 ? nullptr : &s;
  }
  /// RT side: true if a write happened after the last readNewest().
  bool hasNewData() const { return (middle_.load(std::memory_order_acquire) & kFresh) != 0; }

  /// Number of write() calls so far (any thread; approximate while writers run).
  std::uint64_t writes() const {
    std::lock_guard<std::mutex> lk(writer_mutex_);
    return writes_;
  }

 private:
  static constexpr std::uint8_t kIndexMask = 0x3;
  static constexpr std::uint8_t kFresh = 0x4;

  void publishBack() {
    // Hand the filled back slot to the middle and take the previous middle as the next back.
    back_ = middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel) &
            kIndexMask;
  }

  Sample slots_[3];
  std::atomic<std::uint8_t> middle_{1};  // index of the shared slot | kFresh
  std::uint8_t back_ = 0;                // writer-owned (under writer_mutex_)
  std::uint8_t front_ = 2;               // reader-owned
  mutable std::mutex writer_mutex_;
  std::uint64_t writes_ = 0;             // under writer_mutex_
};

}  // namespace ros_util
}  // namespace swarm_teleop
