// The receiving end of one LCM port, read from the loop's own thread (docs/realtime.md, "LCM
// without a receive thread").
//
// LCM's udpm provider reads each datagram in a receive thread of its own, queues it, and wakes
// the handling thread through a pipe: per message one thread wake-up, a pipe write and read, a
// lock, and a select() per handle call. A loop that polls its inputs once per period (every
// node here: drainLcm) needs none of it. On a udpm URL, LcmReader reads the port's multicast
// socket itself, without blocking, from the thread that calls drain(): one recv() per datagram
// and one more that finds the socket empty. Measured on a 2-core VM at 2.5 kHz: 3.6 us of CPU
// per message against 15.6 us through LCM's thread (docs/benchmarks.md).
//
// It speaks LCM's wire format (LCM's own publishers send, lcm-spy and lcm-logger still listen):
// a short datagram is "LC02" (big-endian 0x4c433032), a 32-bit sequence number, the channel
// name NUL-terminated, the payload. Fragmented messages ("LC03": LCM 1.3 fragments a message
// of more than 65 499 bytes) are not reassembled: every type of the links is below 300 bytes
// (checked by test_lcm_reader), so a fragment is never one of ours; it is counted (fragments())
// and dropped. The socket is
// set up as LCM's: SO_REUSEADDR, bound to the port on every address, the group joined on the
// default interface, SO_RCVBUF from the URL's recv_buf_size.
//
// Any other URL (memq://, file://, ...) is served by an lcm::LCM underneath, with the same
// interface: the in-process tests keep running on memq://.
//
// Channels are matched exactly (no regular expressions). A datagram on a channel nobody
// subscribed to goes to the ForeignChannels counter when one is set (foreign_channels.hpp), and
// is dropped. Not thread-safe: one thread subscribes and drains; the counters are atomic and
// may be read from any thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace lcm {
class LCM;
class Subscription;
struct ReceiveBuffer;
}  // namespace lcm

namespace swarm_teleop {
namespace links {

class ForeignChannels;

/// A udpm URL's group and port: udpm://A.B.C.D[:PORT][?opt=v&...]; LCM's default port 7667.
struct UdpmAddress {
  std::string group;        // dotted quad
  int port = 7667;
  int recv_buf_size = 0;    // bytes; 0: the kernel's default
};
/// Parses a udpm:// URL; false (with *error naming the URL) when it is not one or is malformed.
bool parseUdpmUrl(const std::string& url, UdpmAddress* out, std::string* error);

/// LCM's limit of a short (unfragmented) message: channel, header and payload in one datagram
/// (LCM_SHORT_MESSAGE_MAX_SIZE of LCM 1.3's udpm provider).
constexpr std::size_t kLcmShortMessageMax_B = 65499;

class LcmReader {
 public:
  using Handler = std::function<void(const lcm::ReceiveBuffer*)>;

  /// How a udpm:// URL is read: its socket directly (the default), or through an lcm::LCM and
  /// its receive thread, as any other URL is (for comparison, and as a fallback).
  enum class Udpm { kDirect, kThroughLcm };
  /// Opens `url`: a direct socket for udpm:// (unless kThroughLcm), an lcm::LCM otherwise.
  /// Throws std::runtime_error naming the URL when it cannot be opened.
  explicit LcmReader(const std::string& url, Udpm udpm = Udpm::kDirect);
  /// Non-owning: reads through `shared` (which must outlive this), e.g. the one memq:// instance
  /// of an in-process test that also publishes on it.
  explicit LcmReader(lcm::LCM& shared, const std::string& label = "memq://");
  ~LcmReader();
  LcmReader(const LcmReader&) = delete;
  LcmReader& operator=(const LcmReader&) = delete;

  /// Calls *handler (which must outlive the reader) for each message on `channel` (exact name;
  /// a second subscription of a channel replaces the first).
  void subscribe(const std::string& channel, Handler* handler);
  /// Removes the handler of `channel` (nothing when there is none).
  void unsubscribe(const std::string& channel);
  /// Messages on channels without a handler go to `counter` (must stay valid until replaced or
  /// the reader is gone; nullptr: dropped silently).
  void setForeignCounter(ForeignChannels* counter);

  /// Dispatches every message already received (at most max_messages), never blocking. Returns
  /// the number handled, the count so far when interrupted by a signal (EINTR), -1 on a socket
  /// or LCM error.
  int drain(int max_messages = std::numeric_limits<int>::max());
  /// Waits up to timeout_ms for a message, then drain()s: > 0 handled, 0 none, -1 error
  /// (errno EINTR when interrupted), as lcm::LCM::handleTimeout.
  int handleTimeout(int timeout_ms);
  /// The descriptor to poll() for readability.
  int fileno() const;

  /// The URL opened.
  const std::string& url() const { return url_; }
  /// True when the port is read directly (udpm://), false when through an lcm::LCM.
  bool direct() const { return fd_ >= 0; }
  /// The lcm::LCM underneath when !direct() (nullptr otherwise).
  lcm::LCM* lcmInstance() const { return lcm_; }
  /// Datagrams dropped: not LCM ("LC02"/"LC03" magic missing, no NUL-terminated channel);
  /// fragments of large messages (never one of the links').
  std::uint64_t malformed() const { return malformed_.load(std::memory_order_relaxed); }
  std::uint64_t fragments() const { return fragments_.load(std::memory_order_relaxed); }

 private:
  struct Sub {
    std::string channel;
    Handler* handler;
    lcm::Subscription* lcm_sub;  // the lcm::LCM path's subscription (nullptr on a direct port)
  };
  void dispatch(const char* channel, const lcm::ReceiveBuffer& rb);
  int drainSocket(int max_messages);

  std::string url_;
  int fd_ = -1;
  std::unique_ptr<lcm::LCM> owned_lcm_;   // non-udpm URLs
  lcm::LCM* lcm_ = nullptr;               // owned_lcm_ or the shared instance (nullptr: direct)
  lcm::Subscription* lcm_foreign_ = nullptr;
  std::vector<Sub> subs_;
  ForeignChannels* foreign_ = nullptr;
  std::vector<char> buf_;
  std::atomic<std::uint64_t> malformed_{0}, fragments_{0};
};

/// The reader mode the environment asks for: SWARM_TELEOP_LCM_RECEIVE_THREAD=1 selects
/// kThroughLcm (LCM's own receive thread), anything else kDirect.
LcmReader::Udpm udpmModeFromEnvironment();

/// Datagrams dropped by every reader of this process (malformed + fragments), for diagnostics.
std::uint64_t lcmReaderDroppedInProcess();

}  // namespace links
}  // namespace swarm_teleop
