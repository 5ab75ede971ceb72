#pragma once
/// Chamber profile files (TOML, format "tvac-profile/1"; docs/formats.md). A profile is checked
/// in full when read: every field, every target against the chamber's limits and every ramp
/// against its maximum rates. Any problem throws tvac::InputError naming file, line and field.

#include <string>
#include <string_view>
#include <vector>

#include "common/toml_reader.h"
#include "profiles/chamber_profile.h"

namespace tvac::profiles {

/// Parses profile text; `file` names it in messages.
Profile parseProfile(std::string_view text, const std::string& file);

/// Loads a profile from a path, or "builtin:NAME" for a shipped one (builtin:test1, ...).
Profile loadProfile(const std::string& spec);

/// The text behind a profile spec (a file's content or a built-in's), as loadProfile() reads it.
std::string profileText(const std::string& spec);

/// A [chamber] table (a profile's or a campaign's): limits and rates, each within its range.
ChamberCapability parseChamberCapability(const toml::Table& t);

/// Why the profile's start or a segment's target lies outside `chamber`'s limits ("segment
/// 'apogee' (line 30) asks -60 °C, outside [-40, 85] °C"), or "" if none does.
std::string outsideChamber(const Profile& p, const ChamberCapability& chamber);

/// Names of the built-in profiles, as "builtin:NAME".
std::vector<std::string> builtinProfiles();

}  // namespace tvac::profiles
