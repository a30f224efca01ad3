#include "swarm_teleop/core/tracking_leash.hpp"

#include <sstream>

namespace swarm_teleop {
namespace core {

void TrackingLeashParams::validate() const {
  requireAbove("vp.leash_free_m", free_m, 0.0, 10.0);
  requireAbove("vp.leash_stop_m", stop_m, 0.0, 10.0);
  if (!(free_m < stop_m)) {
    std::ostringstream os;
    os << "vp.leash_free_m = " << free_m << " must be < vp.leash_stop_m = " << stop_m;
    throw ParamError(os.str());
  }
}

TrackingLeash::TrackingLeash() : TrackingLeash(TrackingLeashParams{}) {}

TrackingLeash::TrackingLeash(const TrackingLeashParams& params) : p_(params) { p_.validate(); }

double TrackingLeash::sigma(double e) const {
  if (!(e >= 0.0)) return 0.0;
  if (e <= p_.free_m) return 1.0;
  if (e >= p_.stop_m) return 0.0;
  const double s = (p_.stop_m - e) / (p_.stop_m - p_.free_m);  // 1 at e_0, 0 at e_1
  return s * s * (3.0 - 2.0 * s);                               // smoothstep: C^1 at both ends
}

Vec3 TrackingLeash::apply(const Vec3& ut, const Vec3& p, const Vec3& x) const {
  if (!p_.enabled) return ut;
  const Vec3 e = p - x;
  const double n = e.norm();
  if (!(n > p_.free_m)) return ut;  // the common case: untouched, bit for bit (also a NaN error)
  const Vec3 e_hat = e / n;
  const double away = ut.dot(e_hat);
  if (!(away > 0.0)) return ut;  // toward the UAV: kept
  return ut - (1.0 - sigma(n)) * away * e_hat;
}

}  // namespace core
}  // namespace swarm_teleop
