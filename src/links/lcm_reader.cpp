// The receiving end of one LCM port, read without LCM's receive thread (lcm_reader.hpp).
#include "swarm_teleop/links/lcm_reader.hpp"

#include <lcm/lcm-cpp.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "swarm_teleop/links/foreign_channels.hpp"
#include "swarm_teleop/links/preflight.hpp"

namespace swarm_teleop {
namespace links {

namespace {

constexpr std::uint32_t kMagicShort = 0x4c433032;  // "LC02": one datagram per message
constexpr std::uint32_t kMagicLong = 0x4c433033;   // "LC03": a fragment of a large message
constexpr std::size_t kMaxChannel = 63;            // LCM_MAX_CHANNEL_NAME_LENGTH
constexpr std::size_t kDatagramMax = 65536;

std::uint32_t bigEndian32(const char* p) {
  std::uint32_t v;
  std::memcpy(&v, p, sizeof v);
  return ntohl(v);
}

std::int64_t realtimeNow_us() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

std::string errnoText(const std::string& what) { return what + ": " + std::strerror(errno); }

std::atomic<std::uint64_t> g_dropped_in_process{0};

}  // namespace

std::uint64_t lcmReaderDroppedInProcess() { return g_dropped_in_process.load(std::memory_order_relaxed); }

bool parseUdpmUrl(const std::string& url, UdpmAddress* out, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = "LCM URL '" + url + "': " + why;
    return false;
  };
  if (url.rfind("udpm://", 0) != 0) return fail("not a udpm:// URL");
  UdpmAddress a;
  const std::string rest = url.substr(7);
  const std::size_t q = rest.find('?');
  const std::string hostport = rest.substr(0, q);
  const std::size_t colon = hostport.find(':');
  a.group = hostport.substr(0, colon);
  in_addr ia{};
  if (inet_pton(AF_INET, a.group.c_str(), &ia) != 1) return fail("'" + a.group + "' is not an IPv4 address");
  if ((ntohl(ia.s_addr) >> 28) != 0xE) return fail(a.group + " is not a multicast group (224.0.0.0/4)");
  if (colon != std::string::npos) {
    const std::string p = hostport.substr(colon + 1);
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(p.c_str(), &end, 10);
    if (p.empty() || *end != '\0' || errno != 0 || v < 1 || v > 65535) return fail("port '" + p + "' is not in [1, 65535]");
    a.port = static_cast<int>(v);
  }
  if (q != std::string::npos) {
    std::string opts = rest.substr(q + 1);
    std::size_t pos = 0;
    while (pos <= opts.size()) {
      const std::size_t amp = opts.find('&', pos);
      const std::string kv = opts.substr(pos, amp == std::string::npos ? std::string::npos : amp - pos);
      const std::size_t eq = kv.find('=');
      if (!kv.empty() && eq != std::string::npos && kv.substr(0, eq) == "recv_buf_size") {
        char* end = nullptr;
        errno = 0;
        const long v = std::strtol(kv.c_str() + eq + 1, &end, 10);
        if (*end != '\0' || errno != 0 || v < 0 || v > (1L << 30)) return fail("recv_buf_size '" + kv.substr(eq + 1) + "'");
        a.recv_buf_size = static_cast<int>(v);
      }
      if (amp == std::string::npos) break;
      pos = amp + 1;
    }
  }
  *out = a;
  return true;
}

LcmReader::Udpm udpmModeFromEnvironment() {
  const char* v = std::getenv("SWARM_TELEOP_LCM_RECEIVE_THREAD");
  return v != nullptr && std::string(v) == "1" ? LcmReader::Udpm::kThroughLcm : LcmReader::Udpm::kDirect;
}

LcmReader::LcmReader(const std::string& url, Udpm udpm) : url_(url) {
  if (url.rfind("udpm://", 0) != 0 || udpm == Udpm::kThroughLcm) {
    owned_lcm_ = std::make_unique<lcm::LCM>(url);
    if (!owned_lcm_->good()) throw std::runtime_error("cannot open LCM on " + url);
    lcm_ = owned_lcm_.get();
    return;
  }
  UdpmAddress a;
  std::string err;
  if (!parseUdpmUrl(url, &a, &err)) throw std::runtime_error(err);
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error(errnoText("LcmReader " + url + ": socket"));
  auto fail = [&](const std::string& what) {
    const std::string msg = errnoText("LcmReader " + url + ": " + what);
    ::close(fd);
    throw std::runtime_error(msg);
  };
  // As LCM's udpm provider: every process on the host may read the port (SO_REUSEADDR), and
  // the socket takes the group's datagrams from any interface.
  const int one = 1;
  if (::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0) fail("SO_REUSEADDR");
  if (a.recv_buf_size > 0 && ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &a.recv_buf_size, sizeof a.recv_buf_size) != 0) {
    fail("SO_RCVBUF");
  }
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(a.port));
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) fail("bind to port " + std::to_string(a.port));
  ip_mreq mreq{};
  inet_pton(AF_INET, a.group.c_str(), &mreq.imr_multiaddr);
  mreq.imr_interface.s_addr = htonl(INADDR_ANY);
  if (::setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) != 0) {
    const std::string msg = errnoText("LCM multicast on " + url + " is not routable: joining " + a.group + " failed") +
                            "; " + lcmMulticastFixAdvice();
    ::close(fd);
    throw std::runtime_error(msg);
  }
  fd_ = fd;
  buf_.resize(kDatagramMax);
}

LcmReader::LcmReader(lcm::LCM& shared, const std::string& label) : url_(label), lcm_(&shared) {}

LcmReader::~LcmReader() {
  if (lcm_ != nullptr) {
    for (const Sub& s : subs_) {
      if (s.lcm_sub != nullptr) lcm_->unsubscribe(s.lcm_sub);
    }
    if (lcm_foreign_ != nullptr) lcm_->unsubscribe(lcm_foreign_);
  }
  if (fd_ >= 0) ::close(fd_);
}

void LcmReader::subscribe(const std::string& channel, Handler* handler) {
  unsubscribe(channel);
  Sub s{channel, handler, nullptr};
  if (lcm_) {
    s.lcm_sub = lcm_->subscribeFunction(
        channel, +[](const lcm::ReceiveBuffer* rb, const std::string&, Handler* h) { (*h)(rb); }, handler);
  }
  subs_.push_back(s);
}

void LcmReader::unsubscribe(const std::string& channel) {
  for (auto it = subs_.begin(); it != subs_.end(); ++it) {
    if (it->channel != channel) continue;
    if (lcm_ && it->lcm_sub != nullptr) lcm_->unsubscribe(it->lcm_sub);
    subs_.erase(it);
    return;
  }
}

void LcmReader::setForeignCounter(ForeignChannels* counter) {
  if (lcm_ != nullptr && lcm_foreign_ != nullptr) {
    lcm_->unsubscribe(lcm_foreign_);
    lcm_foreign_ = nullptr;
  }
  foreign_ = counter;
  if (lcm_ != nullptr && counter != nullptr) lcm_foreign_ = subscribeForeignChannels(*lcm_, counter);
}

void LcmReader::dispatch(const char* channel, const lcm::ReceiveBuffer& rb) {
  for (const Sub& s : subs_) {
    if (s.channel == channel) {
      (*s.handler)(&rb);
      return;
    }
  }
  if (foreign_ != nullptr) (void)foreign_->check(channel);
}

int LcmReader::drainSocket(int max_messages) {
  int n = 0;
  while (n < max_messages) {
    const ssize_t len = ::recv(fd_, buf_.data(), buf_.size(), 0);
    if (len < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return n;
      return -1;
    }
    const auto size = static_cast<std::size_t>(len);
    const std::uint32_t magic = size >= 8 ? bigEndian32(buf_.data()) : 0;
    if (magic == kMagicLong) {
      fragments_.fetch_add(1, std::memory_order_relaxed);
      g_dropped_in_process.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    const char* channel = buf_.data() + 8;
    const void* nul = magic == kMagicShort ? std::memchr(channel, '\0', std::min(size - 8, kMaxChannel + 1)) : nullptr;
    if (nul == nullptr) {
      malformed_.fetch_add(1, std::memory_order_relaxed);
      g_dropped_in_process.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    const char* payload = static_cast<const char*>(nul) + 1;
    lcm::ReceiveBuffer rb{};
    rb.data = const_cast<char*>(payload);
    rb.data_size = static_cast<std::uint32_t>(size - static_cast<std::size_t>(payload - buf_.data()));
    rb.recv_utime = realtimeNow_us();
    dispatch(channel, rb);
    ++n;
  }
  return n;
}

int LcmReader::drain(int max_messages) {
  if (fd_ >= 0) return drainSocket(max_messages);
  int n = 0;
  while (n < max_messages) {
    const int r = lcm_->handleTimeout(0);
    if (r < 0) return errno == EINTR ? n : -1;
    if (r == 0) return n;
    ++n;
  }
  return n;
}

int LcmReader::handleTimeout(int timeout_ms) {
  if (fd_ < 0) return lcm_->handleTimeout(timeout_ms);
  pollfd p{fd_, POLLIN, 0};
  const int r = ::poll(&p, 1, timeout_ms < 0 ? -1 : timeout_ms);
  if (r < 0) return -1;
  if (r == 0) return 0;
  return drainSocket(std::numeric_limits<int>::max());
}

int LcmReader::fileno() const { return fd_ >= 0 ? fd_ : lcm_->getFileno(); }

}  // namespace links
}  // namespace swarm_teleop
