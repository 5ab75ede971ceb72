#pragma once
/// The bench's instrument roles as a type, not as strings: each has its name (the campaign's
/// [instruments.NAME], the record's device, the simulators' link) and its place in every per-role
/// table, always in this order: chamber, gauge, reference, payload.

#include <array>
#include <cstddef>
#include <string>
#include <string_view>

namespace tvac::bench {

enum class Role { kChamber, kGauge, kReference, kPayload };

inline constexpr std::array<Role, 4> kRoles = {Role::kChamber, Role::kGauge, Role::kReference,
                                               Role::kPayload};

inline constexpr std::string_view roleName(Role r) {
  constexpr std::string_view kNames[] = {"chamber", "gauge", "reference", "payload"};
  return kNames[static_cast<std::size_t>(r)];
}
inline std::string roleText(Role r) { return std::string(roleName(r)); }

/// One value per role.
template <typename T>
class PerRole {
 public:
  T& operator[](Role r) { return v_[static_cast<std::size_t>(r)]; }
  const T& operator[](Role r) const { return v_[static_cast<std::size_t>(r)]; }

 private:
  std::array<T, kRoles.size()> v_{};
};

}  // namespace tvac::bench
