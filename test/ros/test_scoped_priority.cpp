// ros_util::ScopedFifoPriority (node_support.hpp): threads created inside the scope inherit
// SCHED_FIFO at the given priority (what openLcm relies on for LCM's receive thread), and the
// caller's own policy is back afterwards. Needs the right to use SCHED_FIFO (root in CI);
// without it the test is reported skipped, not passed.
#include <gtest/gtest.h>

#include <pthread.h>
#include <sched.h>

#include <cstdio>
#include <thread>

#include "swarm_teleop/ros/node_support.hpp"

namespace {
struct Policy {
  int policy = -1, priority = -1;
};
Policy threadPolicy() {  // the calling thread's (pid 0 = this thread on Linux)
  Policy p;
  sched_param sp{};
  p.policy = sched_getscheduler(0);
  sched_getparam(0, &sp);
  p.priority = sp.sched_priority;
  return p;
}
}  // namespace

TEST(ScopedFifoPriority, ThreadsCreatedInsideInheritItAndTheCallerIsRestored) {
  sched_param probe{};
  probe.sched_priority = 1;
  const Policy before = threadPolicy();
  if (sched_setscheduler(0, SCHED_FIFO, &probe) != 0) GTEST_SKIP() << "SCHED_FIFO not permitted here";
  sched_param back{};
  back.sched_priority = before.priority;
  ASSERT_EQ(sched_setscheduler(0, before.policy, &back), 0);

  Policy inner, child;
  {
    const swarm_teleop::ros_util::ScopedFifoPriority rt(42);
    inner = threadPolicy();
    std::thread t([&] { child = threadPolicy(); });
    t.join();
  }
  const Policy after = threadPolicy();
  std::printf("  before %d/%d, inside %d/%d, child created inside %d/%d, after %d/%d (SCHED_FIFO = %d)\n",
              before.policy, before.priority, inner.policy, inner.priority, child.policy, child.priority,
              after.policy, after.priority, SCHED_FIFO);
  EXPECT_EQ(inner.policy, SCHED_FIFO);
  EXPECT_EQ(inner.priority, 42);
  EXPECT_EQ(child.policy, SCHED_FIFO);
  EXPECT_EQ(child.priority, 42);
  EXPECT_EQ(after.policy, before.policy);
  EXPECT_EQ(after.priority, before.priority);
}

TEST(ScopedFifoPriority, ZeroChangesNothing) {
  const Policy before = threadPolicy();
  { const swarm_teleop::ros_util::ScopedFifoPriority rt(0); EXPECT_EQ(threadPolicy().policy, before.policy); }
  EXPECT_EQ(threadPolicy().priority, before.priority);
}
