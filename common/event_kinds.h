#pragma once
/// The kinds of event a run records (docs/record.md), as one table: the recorder's writers, the
/// reports and the operator's window all read it, so a new kind is one row here.

#include <string_view>
#include <vector>

namespace tvac {

/// How an event is shown: marked on the plots and coloured in lists.
enum class EventStyle { kNone, kSegment, kAlarm, kOperator };

struct EventKind {
  std::string_view name;
  EventStyle style;
  std::string_view meaning;  ///< for docs and tooltips
};

/// Every kind, in the order docs/record.md lists them.
const std::vector<EventKind>& eventKinds();
/// The style of a kind; kNone for a kind not in the table (a newer record's).
EventStyle eventStyle(std::string_view kind);

}  // namespace tvac
