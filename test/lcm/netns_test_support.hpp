// Shared by the tests of test/lcm that need real multicast: a child process in a fresh network
// namespace of its own (root; the caller skips on 77 otherwise), and checks inside the child.
#pragma once

#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>

namespace swarm_teleop {
namespace test {

/// Runs `body` (returning an exit status) in a child process inside a fresh network namespace
/// after the shell commands `setup`; returns the child's exit status, 77 when the namespace
/// cannot be made or set up (not root), 99 when the child did not exit.
template <class Body>
int inPrivateNetns(const char* setup, Body body) {
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    if (unshare(CLONE_NEWNET) != 0) _exit(77);
    if (std::system(setup) != 0) _exit(77);
    const int rc = body();
    std::fflush(stdout);
    std::fflush(stderr);
    _exit(rc);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 99;
}

/// The setup of a namespace where LCM multicast works: lo up, multicast on, a route to 224/4.
constexpr const char* kMulticastOnLo =
    "ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo";
/// The setup of a namespace without any multicast route.
constexpr const char* kNoMulticastRoute = "ip link set lo up";

}  // namespace test
}  // namespace swarm_teleop

/// In a body of inPrivateNetns: on a failed condition, names it on stderr and returns 1.
#define CHILD_EXPECT(cond)                                                              \
  do {                                                                                  \
    if (!(cond)) {                                                                      \
      std::fprintf(stderr, "%s:%d: child check failed: %s\n", __FILE__, __LINE__, #cond); \
      return 1;                                                                         \
    }                                                                                   \
  } while (0)
