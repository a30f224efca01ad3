// Strict rosparam loading (docs/config.md: a missing or out-of-range
// value refuses to start with a message naming the key and the accepted range; rotors falls
// back silently — don't).
//
// Every loader reads ONE key relative to nh (private "~" handles are the norm), checks the
// XmlRpc type strictly (an int is accepted where a double is expected; a double is accepted
// where an int is expected only if it is integral; "1"/"true" strings are never accepted
// as bool) and the range, and throws ParamLoadError otherwise. The message always carries
// the fully resolved key (nh.resolveName(key)) and the accepted range/type, e.g.
//   "/uav1/controller/rate_hz = 2000 is out of range [1, 1000]"
//   "/uav1/controller/rate_hz is missing (required double in [1, 1000])"
//   "/uav1/controller/rate_hz has type string, expected double in [1, 1000]"
// Ranges are closed intervals [lo, hi]; NaN and +-Inf are always rejected for doubles.
// optional*() variants return the default only when the key is ABSENT; a present value is
// type- and range-checked exactly like the required variants, and an out-of-range default
// is a programming error (also ParamLoadError).
//
// rejectUnknownParams() is typo protection: every parameter under nh's namespace must be
// listed in `known` (relative names; an entry "gains" also covers "gains/kp", i.e.
// dictionary-valued params). Call it after loading, with a private node handle.
#pragma once

#include <ros/node_handle.h>

#include <string>
#include <vector>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace ros_util {

/// A rosparam refused at start-up. Derives from core::ParamError so a node's single
/// `catch (const core::ParamError&)` covers both struct validation and rosparam loading.
class ParamLoadError : public core::ParamError {
 public:
  explicit ParamLoadError(const std::string& what) : core::ParamError(what) {}
};

// ---- required: throw if missing, of the wrong type or out of range ----
double requireParam(const ros::NodeHandle& nh, const std::string& key, double lo, double hi);
int requireIntParam(const ros::NodeHandle& nh, const std::string& key, int lo, int hi);
bool requireBoolParam(const ros::NodeHandle& nh, const std::string& key);
/// allowed empty: any non-empty string; otherwise the value must be one of `allowed`.
std::string requireStringParam(const ros::NodeHandle& nh, const std::string& key,
                               const std::vector<std::string>& allowed = {});
/// A list of exactly n numbers, each in [lo, hi].
std::vector<double> requireVectorParam(const ros::NodeHandle& nh, const std::string& key,
                                       std::size_t n, double lo, double hi);

// ---- optional: default when absent, otherwise checked like the required variants ----
double optionalParam(const ros::NodeHandle& nh, const std::string& key, double def, double lo,
                     double hi);
int optionalIntParam(const ros::NodeHandle& nh, const std::string& key, int def, int lo, int hi);
bool optionalBoolParam(const ros::NodeHandle& nh, const std::string& key, bool def);
std::string optionalStringParam(const ros::NodeHandle& nh, const std::string& key,
                                const std::string& def,
                                const std::vector<std::string>& allowed = {});
std::vector<double> optionalVectorParam(const ros::NodeHandle& nh, const std::string& key,
                                        const std::vector<double>& def, std::size_t n, double lo,
                                        double hi);

/// Throws ParamLoadError listing every parameter under nh.getNamespace() that is not in
/// `known` (resolved names, with the closest known key as a "did you mean" hint). Refuses to
/// check the global namespace "/" (it holds /rosdistro, /run_id, ... of other nodes).
void rejectUnknownParams(const ros::NodeHandle& nh, const std::vector<std::string>& known);

}  // namespace ros_util
}  // namespace swarm_teleop
