// Strict rosparam loading (gtest with ros::init; needs a ROS master — run via params.test or
// against a running roscore). Every error must name the fully resolved key and the range.
#include <gtest/gtest.h>

#include <ros/ros.h>

#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "swarm_teleop/ros/params.hpp"

namespace rp = swarm_teleop::ros_util;

namespace {

// Runs f, expects ParamLoadError whose message contains every string in `parts`; prints it.
void expectLoadError(const std::function<void()>& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no ParamLoadError thrown";
  } catch (const rp::ParamLoadError& e) {
    std::printf("  ParamLoadError: %s\n", e.what());
    for (const auto& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

class ParamsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ns_ = "/params_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name());
    ros::param::del(ns_);
  }
  void TearDown() override { ros::param::del(ns_); }
  std::string ns_;
};

}  // namespace

TEST_F(ParamsTest, RequiredValuesLoadWithinRange) {
  ros::param::set(ns_ + "/rate_hz", 500);  // an int where a double is expected is fine
  ros::param::set(ns_ + "/gain", 0.25);
  ros::param::set(ns_ + "/count", 4);
  ros::param::set(ns_ + "/count_d", 3.0);  // integral double accepted as int
  ros::param::set(ns_ + "/enabled", true);
  ros::param::set(ns_ + "/mode", std::string("fifo"));
  ros::param::set(ns_ + "/kp", std::vector<double>{1.0, 2.0, 3.0});
  ros::NodeHandle nh(ns_);
  EXPECT_EQ(rp::requireParam(nh, "rate_hz", 1.0, 1000.0), 500.0);
  EXPECT_EQ(rp::requireParam(nh, "gain", 0.0, 1.0), 0.25);
  EXPECT_EQ(rp::requireIntParam(nh, "count", 1, 10), 4);
  EXPECT_EQ(rp::requireIntParam(nh, "count_d", 1, 10), 3);
  EXPECT_TRUE(rp::requireBoolParam(nh, "enabled"));
  EXPECT_EQ(rp::requireStringParam(nh, "mode", {"fifo", "other"}), "fifo");
  EXPECT_EQ(rp::requireVectorParam(nh, "kp", 3, 0.0, 10.0), (std::vector<double>{1.0, 2.0, 3.0}));
  // Bounds are closed.
  EXPECT_EQ(rp::requireParam(nh, "rate_hz", 500.0, 500.0), 500.0);
}

TEST_F(ParamsTest, OutOfRangeNamesResolvedKeyAndRange) {
  ros::param::set(ns_ + "/rate_hz", 2000.0);
  ros::param::set(ns_ + "/count", 11);
  ros::param::set(ns_ + "/kp", std::vector<double>{1.0, 20.0, 3.0});
  ros::NodeHandle nh(ns_);
  expectLoadError([&] { rp::requireParam(nh, "rate_hz", 1.0, 1000.0); },
                  {ns_ + "/rate_hz", "2000", "[1, 1000]"});
  expectLoadError([&] { rp::requireIntParam(nh, "count", 1, 10); }, {ns_ + "/count", "[1, 10]"});
  expectLoadError([&] { rp::requireVectorParam(nh, "kp", 3, 0.0, 10.0); },
                  {ns_ + "/kp[1]", "20", "[0, 10]"});
  // optional variants range-check a present value too.
  expectLoadError([&] { rp::optionalParam(nh, "rate_hz", 100.0, 1.0, 1000.0); },
                  {ns_ + "/rate_hz", "[1, 1000]"});
}

TEST_F(ParamsTest, MissingNamesResolvedKey) {
  ros::NodeHandle nh(ns_);
  expectLoadError([&] { rp::requireParam(nh, "rate_hz", 1.0, 1000.0); },
                  {ns_ + "/rate_hz", "missing", "[1, 1000]"});
  expectLoadError([&] { rp::requireBoolParam(nh, "enabled"); }, {ns_ + "/enabled", "missing"});
  expectLoadError([&] { rp::requireStringParam(nh, "mode", {"a", "b"}); }, {ns_ + "/mode", "{a, b}"});
  expectLoadError([&] { rp::requireVectorParam(nh, "kp", 3, 0.0, 1.0); }, {ns_ + "/kp", "list of 3"});
  // Private handle of the test node: "~x" resolves to /<node name>/x.
  ros::NodeHandle pnh("~");
  expectLoadError([&] { rp::requireParam(pnh, "definitely_absent", 0.0, 1.0); },
                  {ros::this_node::getName() + "/definitely_absent"});
  // Optional: default when absent, and an invalid default is a programming error.
  EXPECT_EQ(rp::optionalParam(nh, "rate_hz", 100.0, 1.0, 1000.0), 100.0);
  EXPECT_EQ(rp::optionalIntParam(nh, "count", 3, 1, 10), 3);
  EXPECT_FALSE(rp::optionalBoolParam(nh, "enabled", false));
  EXPECT_EQ(rp::optionalStringParam(nh, "mode", "a", {"a", "b"}), "a");
  EXPECT_EQ(rp::optionalVectorParam(nh, "kp", {1, 2}, 2, 0.0, 5.0), (std::vector<double>{1, 2}));
  expectLoadError([&] { rp::optionalParam(nh, "rate_hz", 0.0, 1.0, 1000.0); }, {ns_ + "/rate_hz", "default"});
}

TEST_F(ParamsTest, WrongTypesAreRejected) {
  ros::param::set(ns_ + "/rate_hz", std::string("fast"));
  ros::param::set(ns_ + "/count", 2.5);
  ros::param::set(ns_ + "/enabled", 1);
  ros::param::set(ns_ + "/kp", std::vector<double>{1.0, 2.0});
  ros::param::set(ns_ + "/mode", std::string("bogus"));
  ros::NodeHandle nh(ns_);
  expectLoadError([&] { rp::requireParam(nh, "rate_hz", 1.0, 1000.0); }, {ns_ + "/rate_hz", "type string"});
  expectLoadError([&] { rp::requireIntParam(nh, "count", 1, 10); }, {ns_ + "/count", "not an integer"});
  expectLoadError([&] { rp::requireBoolParam(nh, "enabled"); }, {ns_ + "/enabled", "type int"});
  expectLoadError([&] { rp::requireVectorParam(nh, "kp", 3, 0.0, 10.0); }, {ns_ + "/kp", "2 elements"});
  expectLoadError([&] { rp::requireStringParam(nh, "mode", {"fifo", "other"}); }, {ns_ + "/mode", "bogus"});
}

TEST_F(ParamsTest, UnknownKeysAreRejectedWithHint) {
  ros::param::set(ns_ + "/rate_hz", 500.0);
  ros::param::set(ns_ + "/gains/kp", 1.0);  // covered by known entry "gains"
  ros::param::set(ns_ + "/gains/kd", 0.1);
  ros::NodeHandle nh(ns_);
  EXPECT_NO_THROW(rp::rejectUnknownParams(nh, {"rate_hz", "gains", "unused_known"}));
  ros::param::set(ns_ + "/rate_hzz", 400.0);  // typo
  ros::param::set(ns_ + "_sibling/other", 1.0);  // same prefix, different namespace: ignored
  expectLoadError([&] { rp::rejectUnknownParams(nh, {"rate_hz", "gains"}); },
                  {ns_ + "/rate_hzz", "did you mean " + ns_ + "/rate_hz"});
  try {
    rp::rejectUnknownParams(nh, {"rate_hz", "gains"});
  } catch (const rp::ParamLoadError& e) {
    EXPECT_EQ(std::string(e.what()).find("_sibling"), std::string::npos) << e.what();
  }
  ros::param::del(ns_ + "_sibling");
  expectLoadError([&] { rp::rejectUnknownParams(ros::NodeHandle("/"), {}); }, {"global namespace"});
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_params");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
