// A UAV's id, and the one conversion between it and an array index.
//
// The paper numbers its agents 1..N (Section II), and so does everything a user meets: the
// topics (/uav<id>/...), the tf frames, the LCM channels (UAV<id>_IMU) and their `uav_id`
// field, the YAML files (control: [1, 3], a fault's uav:, the leader), the logs and the reports.
// The stack's arrays (agents of core::Formation, stack::Team, the plant's bodies) are indexed
// 0..N-1. UavId carries an id; index() and UavId::ofIndex() are the only places where the two
// numberings meet, so that no other code adds or subtracts 1.
//
// Id 0 is "no UAV" (the default): the device's group on the LCM ports, an unset field. An id is
// a plain value: construction never throws; the code that receives one from outside (a message,
// a file, a parameter) checks inTeam(N) before it uses index().
#pragma once

#include <cstddef>
#include <ostream>
#include <string>

namespace swarm_teleop {
namespace core {

class UavId {
 public:
  /// No UAV (id 0).
  constexpr UavId() = default;
  /// The UAV with id `id` (1-based, as on the wire); any int, checked by the user with inTeam().
  constexpr explicit UavId(int id) : id_(id) {}
  /// The UAV at 0-based array index `index`.
  static constexpr UavId ofIndex(std::size_t index) { return UavId(static_cast<int>(index) + 1); }
  static constexpr UavId ofIndex(int index) { return UavId(index + 1); }

  /// The id as it appears on the wire, in files and in names (1-based; 0 = no UAV).
  constexpr int value() const { return id_; }
  /// The 0-based array index of this UAV. Only for an id >= 1 (isUav(), inTeam()).
  constexpr std::size_t index() const { return static_cast<std::size_t>(id_ - 1); }
  /// index() as an int, for the loops over int agent indices of the stack.
  constexpr int indexInt() const { return id_ - 1; }

  /// True for the id of some UAV (>= 1).
  constexpr bool isUav() const { return id_ >= 1; }
  /// True when this is one of the UAVs 1..num_uavs of a team.
  constexpr bool inTeam(int num_uavs) const { return id_ >= 1 && id_ <= num_uavs; }

  friend constexpr bool operator==(UavId a, UavId b) { return a.id_ == b.id_; }
  friend constexpr bool operator!=(UavId a, UavId b) { return a.id_ != b.id_; }
  friend constexpr bool operator<(UavId a, UavId b) { return a.id_ < b.id_; }

 private:
  int id_ = 0;
};

/// The ids of a team of num_uavs UAVs, in order: for (UavId id : teamIds(N)) visits 1..N.
class TeamIds {
 public:
  class Iterator {
   public:
    constexpr explicit Iterator(int id) : id_(id) {}
    constexpr UavId operator*() const { return UavId(id_); }
    Iterator& operator++() {
      ++id_;
      return *this;
    }
    constexpr bool operator!=(const Iterator& o) const { return id_ != o.id_; }

   private:
    int id_;
  };
  constexpr explicit TeamIds(int num_uavs) : n_(num_uavs < 0 ? 0 : num_uavs) {}
  constexpr Iterator begin() const { return Iterator(1); }
  constexpr Iterator end() const { return Iterator(n_ + 1); }

 private:
  int n_;
};
constexpr TeamIds teamIds(int num_uavs) { return TeamIds(num_uavs); }

/// The id as text, "3": for names ("uav3"), channels ("UAV3_IMU") and messages.
inline std::string to_string(UavId id) { return std::to_string(id.value()); }
inline std::ostream& operator<<(std::ostream& os, UavId id) { return os << id.value(); }

}  // namespace core
}  // namespace swarm_teleop
