#pragma once
/// A run's link to the lab (docs/lab.md): its telemetry on the broker and its record synced into
/// the lab database, as the bench's RunObserver. What `tvac-bench run` (and the operator's
/// window) make when the campaign has a [lab] section or the command line names a broker or a
/// database.

#include <memory>
#include <optional>
#include <ostream>
#include <string>

#include "bench/sequencer.h"
#include "campaign/campaign.h"

namespace tvac::apps {

/// The command line's say over [lab]: each non-empty field replaces the campaign's.
struct LabOverrides {
  std::string broker, database, bench;
};

/// This machine's host name as a bench id (characters a topic level may not hold become '_'):
/// the default of [lab] bench and of `lab sync --bench`, so both name the bench alike.
std::string defaultBenchId();

/// The campaign's [lab] with the overrides; nullopt: no lab (neither a broker nor a database).
/// The bench id defaults to the host name.
std::optional<campaign::LabSettings> labSettings(const campaign::Campaign& c,
                                                 const LabOverrides& o);

/// Connects (up to 3 s for the broker's first answer; the database is tried at once). A refused
/// user name or password throws (InputError, naming the server and the user); an unreachable
/// server is a warning on `out` and the run goes on, the link catching up when it answers.
/// `db` is the record the run writes (the sync reads it).
std::unique_ptr<bench::RunObserver> makeLabLink(const campaign::LabSettings& lab,
                                                const campaign::Campaign& c, const std::string& db,
                                                std::ostream& out);

}  // namespace tvac::apps
