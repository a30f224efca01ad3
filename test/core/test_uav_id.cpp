// Tests of core::UavId, the one conversion between a UAV's id (1..N, as on the wire, in files and
// in names) and its 0-based array index; and of the sets that take ids (AgentSets).
#include <gtest/gtest.h>

#include <sstream>
#include <type_traits>
#include <vector>

#include "swarm_teleop/core/agent_sets.hpp"
#include "swarm_teleop/core/uav_id.hpp"

using namespace swarm_teleop::core;

TEST(UavId, IndexAndOfIndexAreInverse) {
  for (int i = 0; i < 100000; ++i) {
    const UavId id = UavId::ofIndex(i);
    ASSERT_EQ(id.value(), i + 1);
    ASSERT_EQ(id.indexInt(), i);
    ASSERT_EQ(id.index(), static_cast<std::size_t>(i));
    ASSERT_EQ(UavId::ofIndex(id.index()), id);
  }
}

TEST(UavId, DefaultIsNoUavAndTeamMembershipIsTheRangeOneToN) {
  EXPECT_EQ(UavId().value(), 0);
  EXPECT_FALSE(UavId().isUav());
  EXPECT_FALSE(UavId().inTeam(4));
  EXPECT_TRUE(UavId(1).isUav());
  EXPECT_TRUE(UavId(1).inTeam(4));
  EXPECT_TRUE(UavId(4).inTeam(4));
  EXPECT_FALSE(UavId(5).inTeam(4));
  EXPECT_FALSE(UavId(-3).isUav());
  EXPECT_FALSE(UavId(-3).inTeam(4));
  EXPECT_FALSE(UavId(1).inTeam(0));
}

TEST(UavId, IsNotAnInt) {
  // An index passed where an id is expected does not compile: no conversion from or to int.
  static_assert(!std::is_convertible<int, UavId>::value, "an int must not become an id silently");
  static_assert(!std::is_convertible<UavId, int>::value, "an id must not become an int silently");
  static_assert(std::is_trivially_copyable<UavId>::value, "passed by value like an int");
  EXPECT_TRUE(UavId(2) == UavId(2));
  EXPECT_TRUE(UavId(2) != UavId(3));
  EXPECT_TRUE(UavId(2) < UavId(3));
}

TEST(UavId, PrintsItsValue) {
  EXPECT_EQ(to_string(UavId(12)), "12");
  EXPECT_EQ(to_string(UavId::ofIndex(0)), "1");
  std::ostringstream os;
  os << "uav" << UavId(7);
  EXPECT_EQ(os.str(), "uav7");
}

TEST(UavId, TeamIdsVisitOneToNInOrder) {
  std::vector<int> seen;
  for (const UavId id : teamIds(5)) seen.push_back(id.value());
  EXPECT_EQ(seen, (std::vector<int>{1, 2, 3, 4, 5}));
  int n = 0;
  for (const UavId id : teamIds(0)) n += id.value();
  for (const UavId id : teamIds(-2)) n += id.value();
  EXPECT_EQ(n, 0);
}

TEST(UavId, AgentSetsTakeIdsAndRefuseOutsiders) {
  AgentSets sets(4);
  sets.setControlSet({1, 3});
  sets.setSensingSet({4});
  std::vector<int> control, sensing;
  for (const UavId id : teamIds(4)) {
    if (sets.inControl(id)) control.push_back(id.value());
    if (sets.inSensing(id)) sensing.push_back(id.value());
  }
  EXPECT_EQ(control, (std::vector<int>{1, 3}));
  EXPECT_EQ(sensing, (std::vector<int>{4}));
  EXPECT_FALSE(sets.inControl(UavId()));   // no UAV
  EXPECT_FALSE(sets.inControl(UavId(5)));  // not of this team
  EXPECT_FALSE(sets.inSensing(UavId(-1)));
  EXPECT_THROW(sets.setControlSet({0}), ParamError);
  EXPECT_THROW(sets.setSensingSet({5}), ParamError);
}
