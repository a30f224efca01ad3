#include "swarm_teleop/ros/params.hpp"

#include <xmlrpcpp/XmlRpcValue.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace swarm_teleop {
namespace ros_util {

namespace {

using XmlRpc::XmlRpcValue;

const char* typeName(const XmlRpcValue& v) {
  switch (v.getType()) {
    case XmlRpcValue::TypeBoolean: return "bool";
    case XmlRpcValue::TypeInt: return "int";
    case XmlRpcValue::TypeDouble: return "double";
    case XmlRpcValue::TypeString: return "string";
    case XmlRpcValue::TypeDateTime: return "datetime";
    case XmlRpcValue::TypeBase64: return "base64";
    case XmlRpcValue::TypeArray: return "list";
    case XmlRpcValue::TypeStruct: return "dictionary";
    default: return "invalid";
  }
}

std::string rangeText(double lo, double hi) {
  std::ostringstream os;
  os << "[" << lo << ", " << hi << "]";
  return os.str();
}

std::string joined(const std::vector<std::string>& v) {
  std::string s = "{";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s + "}";
}

// Fetches the raw value uncached: start-up only, and a cached read could miss a param set
// just before by a launch file in a race with the cache subscription.
bool fetch(const ros::NodeHandle& nh, const std::string& key, XmlRpcValue& v) {
  return nh.getParam(key, v);
}

[[noreturn]] void throwMissing(const std::string& resolved, const std::string& expected) {
  throw ParamLoadError(resolved + " is missing (required " + expected + ")");
}
[[noreturn]] void throwType(const std::string& resolved, const XmlRpcValue& v,
                            const std::string& expected) {
  throw ParamLoadError(resolved + " has type " + typeName(v) + ", expected " + expected);
}

// A number (int or double) from v, or false.
bool asNumber(XmlRpcValue& v, double& out) {
  if (v.getType() == XmlRpcValue::TypeDouble) {
    out = static_cast<double>(v);
    return true;
  }
  if (v.getType() == XmlRpcValue::TypeInt) {
    out = static_cast<int>(v);
    return true;
  }
  return false;
}

double checkDouble(const std::string& resolved, XmlRpcValue& v, double lo, double hi) {
  const std::string expected = "double in " + rangeText(lo, hi);
  double d = 0.0;
  if (!asNumber(v, d)) throwType(resolved, v, expected);
  if (!std::isfinite(d) || d < lo || d > hi) {
    std::ostringstream os;
    os << resolved << " = " << d << " is out of range " << rangeText(lo, hi);
    throw ParamLoadError(os.str());
  }
  return d;
}

int checkInt(const std::string& resolved, XmlRpcValue& v, int lo, int hi) {
  const std::string expected = "int in " + rangeText(lo, hi);
  long long i = 0;
  if (v.getType() == XmlRpcValue::TypeInt) {
    i = static_cast<int>(v);
  } else if (v.getType() == XmlRpcValue::TypeDouble) {
    // roscpp's getParam(int&) silently rounds 2.7 to 3; a non-integral value is a typo.
    const double d = static_cast<double>(v);
    if (!std::isfinite(d) || d != std::floor(d) || std::fabs(d) > 2e9) {
      std::ostringstream os;
      os << resolved << " = " << d << " is not an integer, expected " << expected;
      throw ParamLoadError(os.str());
    }
    i = static_cast<long long>(d);
  } else {
    throwType(resolved, v, expected);
  }
  if (i < lo || i > hi) {
    std::ostringstream os;
    os << resolved << " = " << i << " is out of range " << rangeText(lo, hi);
    throw ParamLoadError(os.str());
  }
  return static_cast<int>(i);
}

bool checkBool(const std::string& resolved, XmlRpcValue& v) {
  if (v.getType() != XmlRpcValue::TypeBoolean) throwType(resolved, v, "bool (true/false)");
  return static_cast<bool>(v);
}

std::string checkString(const std::string& resolved, XmlRpcValue& v,
                        const std::vector<std::string>& allowed) {
  const std::string expected =
      allowed.empty() ? std::string("non-empty string") : "one of " + joined(allowed);
  if (v.getType() != XmlRpcValue::TypeString) throwType(resolved, v, expected);
  const std::string s = static_cast<std::string>(v);
  if (allowed.empty() ? s.empty()
                      : std::find(allowed.begin(), allowed.end(), s) == allowed.end()) {
    throw ParamLoadError(resolved + " = \"" + s + "\" is not allowed, expected " + expected);
  }
  return s;
}

std::vector<double> checkVector(const std::string& resolved, XmlRpcValue& v, std::size_t n,
                                double lo, double hi) {
  const std::string expected =
      "list of " + std::to_string(n) + " doubles in " + rangeText(lo, hi);
  if (v.getType() != XmlRpcValue::TypeArray) throwType(resolved, v, expected);
  if (static_cast<std::size_t>(v.size()) != n) {
    throw ParamLoadError(resolved + " has " + std::to_string(v.size()) + " elements, expected " +
                         expected);
  }
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    out[i] = checkDouble(resolved + "[" + std::to_string(i) + "]", v[static_cast<int>(i)], lo, hi);
  }
  return out;
}

void checkDefault(bool ok, const std::string& resolved, const std::string& what) {
  if (!ok) throw ParamLoadError("default of " + resolved + " is invalid: " + what);
}

std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace

double requireParam(const ros::NodeHandle& nh, const std::string& key, double lo, double hi) {
  const std::string resolved = nh.resolveName(key);
  XmlRpcValue v;
  if (!fetch(nh, key, v)) throwMissing(resolved, "double in " + rangeText(lo, hi));
  return checkDouble(resolved, v, lo, hi);
}

int requireIntParam(const ros::NodeHandle& nh, const std::string& key, int lo, int hi) {
  const std::string resolved = nh.resolveName(key);
  XmlRpcValue v;
  if (!fetch(nh, key, v)) throwMissing(resolved, "int in " + rangeText(lo, hi));
  return checkInt(resolved, v, lo, hi);
}

bool requireBoolParam(const ros::NodeHandle& nh, const std::string& key) {
  const std::string resolved = nh.resolveName(key);
  XmlRpcValue v;
  if (!fetch(nh, key, v)) throwMissing(resolved, "bool (true/false)");
  return checkBool(resolved, v);
}

std::string requireStringParam(const ros::NodeHandle& nh, const std::string& key,
                               const std::vector<std::string>& allowed) {
  const std::string resolved = nh.resolveName(key);
  XmlRpcValue v;
  if (!fetch(nh, key, v)) {
    throwMissing(resolved, allowed.empty() ? std::string("non-empty string")
                                           : "one of " + joined(allowed));
  }
  return checkString(resolved, v, allowed);
}

std::vector<double> requireVectorParam(const ros::NodeHandle& nh, const std::string& key,
                                       std::size_t n, double lo, double hi) {
  const std::string resolved = nh.resolveName(key);
  XmlRpcValue v;
  if (!fetch(nh, key, v)) {
    throwMissing(resolved, "list of " + std::to_string(n) + " doubles in " + rangeText(lo, hi));
  }
  return checkVector(resolved, v, n, lo, hi);
}

double optionalParam(const ros::NodeHandle& nh, const std::string& key, double def, double lo,
                     double hi) {
  const std::string resolved = nh.resolveName(key);
  checkDefault(std::isfinite(def) && def >= lo && def <= hi, resolved,
               std::to_string(def) + " not in " + rangeText(lo, hi));
  XmlRpcValue v;
  if (!fetch(nh, key, v)) return def;
  return checkDouble(resolved, v, lo, hi);
}

int optionalIntParam(const ros::NodeHandle& nh, const std::string& key, int def, int lo, int hi) {
  const std::string resolved = nh.resolveName(key);
  checkDefault(def >= lo && def <= hi, resolved, std::to_string(def) + " not in " + rangeText(lo, hi));
  XmlRpcValue v;
  if (!fetch(nh, key, v)) return def;
  return checkInt(resolved, v, lo, hi);
}

bool optionalBoolParam(const ros::NodeHandle& nh, const std::string& key, bool def) {
  const std::string resolved = nh.resolveName(key);
  XmlRpcValue v;
  if (!fetch(nh, key, v)) return def;
  return checkBool(resolved, v);
}

std::string optionalStringParam(const ros::NodeHandle& nh, const std::string& key,
                                const std::string& def, const std::vector<std::string>& allowed) {
  const std::string resolved = nh.resolveName(key);
  checkDefault(allowed.empty() ? !def.empty()
                               : std::find(allowed.begin(), allowed.end(), def) != allowed.end(),
               resolved, "\"" + def + "\"");
  XmlRpcValue v;
  if (!fetch(nh, key, v)) return def;
  return checkString(resolved, v, allowed);
}

std::vector<double> optionalVectorParam(const ros::NodeHandle& nh, const std::string& key,
                                        const std::vector<double>& def, std::size_t n, double lo,
                                        double hi) {
  const std::string resolved = nh.resolveName(key);
  bool ok = def.size() == n;
  for (double d : def) ok = ok && std::isfinite(d) && d >= lo && d <= hi;
  checkDefault(ok, resolved, "needs " + std::to_string(n) + " values in " + rangeText(lo, hi));
  XmlRpcValue v;
  if (!fetch(nh, key, v)) return def;
  return checkVector(resolved, v, n, lo, hi);
}

void rejectUnknownParams(const ros::NodeHandle& nh, const std::vector<std::string>& known) {
  const std::string ns = nh.getNamespace();
  if (ns.empty() || ns == "/") {
    throw ParamLoadError("rejectUnknownParams: refusing to check the global namespace \"/\"; "
                         "pass a private node handle (ros::NodeHandle(\"~\"))");
  }
  std::vector<std::string> names;
  if (!nh.getParamNames(names)) {
    throw ParamLoadError("rejectUnknownParams: cannot list parameters under " + ns +
                         " (master unreachable)");
  }
  const std::string prefix = ns + "/";
  std::vector<std::string> unknown;
  for (const std::string& full : names) {
    if (full.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rel = full.substr(prefix.size());
    bool ok = false;
    for (const std::string& k0 : known) {
      // Accept "~key", "key/" and "/abs/ns/key" spellings of the same key.
      std::string k = k0;
      if (!k.empty() && k[0] == '~') k = k.substr(1);
      if (k.compare(0, prefix.size(), prefix) == 0) k = k.substr(prefix.size());
      while (!k.empty() && k.back() == '/') k.pop_back();
      if (rel == k || (rel.size() > k.size() && rel.compare(0, k.size(), k) == 0 && rel[k.size()] == '/')) {
        ok = true;
        break;
      }
    }
    if (!ok) unknown.push_back(full);
  }
  if (unknown.empty()) return;
  std::sort(unknown.begin(), unknown.end());
  std::ostringstream os;
  os << "unknown parameter" << (unknown.size() > 1 ? "s" : "") << " under " << ns << ":";
  for (const std::string& u : unknown) {
    os << " " << u;
    const std::string rel = u.substr(prefix.size());
    std::string best;
    std::size_t best_d = std::numeric_limits<std::size_t>::max();
    for (const std::string& k : known) {
      const std::size_t d = editDistance(rel, k);
      if (d < best_d) {
        best_d = d;
        best = k;
      }
    }
    if (!best.empty() && best_d <= std::max<std::size_t>(2, rel.size() / 3)) {
      os << " (did you mean " << prefix << best << "?)";
    }
    os << ";";
  }
  os << " known keys: " << joined(known);
  throw ParamLoadError(os.str());
}

}  // namespace ros_util
}  // namespace swarm_teleop
