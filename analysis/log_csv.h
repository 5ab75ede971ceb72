#pragma once
/// Sample logs: CSV with a '#' metadata header (format "tvac-log/1"; docs/formats.md).
/// The writer is used by `tvac-bench simulate`; the reader streams a log row by row, so memory
/// does not grow with its length.

#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "twin/twin.h"

namespace tvac::analysis {

inline constexpr const char* kLogFormat = "tvac-log/1";

/// Writes a twin run to a log file. The file is flushed at every sample, so an interrupted
/// run leaves every sample written so far.
class LogWriter {
 public:
  /// Throws InputError if the file cannot be created.
  LogWriter(const std::string& path, const std::vector<std::pair<std::string, std::string>>& meta,
            int nodes);
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  void write(const twin::TwinSample& s);
  /// Flushes and closes; throws InputError on a write error (e.g. disk full).
  void close();

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  int nodes_;
};

/// One row of a log, as the estimator needs it.
/// One row. A missing value (an empty field, or nan) is NaN; the time never is.
struct LogRow {
  double t_s = 0.0;
  int segment = 0;
  std::vector<double> node_c;  ///< T0..T(N-1)
  double heater_w = 0.0;
  double reference_c = 0.0;
  double pressure_kpa = std::numeric_limits<double>::quiet_NaN();  ///< NaN without a p_kpa column
};

/// A log is at most this big (24 h at 10 Hz is about 90 MB), one line at most kMaxLogLine.
inline constexpr std::uintmax_t kMaxLogBytes = 4ull << 30;
inline constexpr std::size_t kMaxLogLine = 64u << 10;
/// Segments are numbered from 0; a profile has far fewer.
inline constexpr int kMaxSegment = 10000;

/// Streams a log. Throws InputError naming the file, line and column for anything malformed.
/// Rows are taken as real loggers write them: time stamps need not lie on a grid and the period
/// may change, but time must increase. A row that repeats the row before exactly (every value,
/// its time within kRepeatTolerance_s) is a logger's double write: dropped and counted. Two
/// different rows at one time, or time going back, are refused naming the line.
class LogReader {
 public:
  /// `nodes` is how many T<i>_c columns the estimator needs: the log must have exactly that many
  /// (a model of another node count is refused, naming the columns).
  LogReader(const std::string& path, int nodes);
  /// A log already open (a pipe, memory through fmemopen): the reader owns and closes `file`;
  /// `name` stands for it in messages.
  LogReader(std::FILE* file, std::string name, int nodes);
  ~LogReader();
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;

  /// Metadata from the '# key: value' lines before the header.
  const std::map<std::string, std::string>& metadata() const { return meta_; }
  /// Reads the next row; false at the end of the file.
  bool next(LogRow& row);
  int line() const { return line_; }
  /// Bytes read so far (whole lines), to estimate how many rows are left from the file's size.
  std::uintmax_t consumed() const { return consumed_; }
  const std::string& path() const { return path_; }
  /// Rows dropped as exact repeats of the row before.
  std::size_t repeatedRows() const { return repeated_; }
  /// The metadata's sample_period_s, checked (a positive number, InputError naming the field
  /// otherwise); none when the log has no such line.
  std::optional<double> metadataPeriod() const { return meta_period_; }
  /// The line of a metadata key (for messages), 0 if it has none.
  int metadataLine(const std::string& key) const;

  static constexpr double kRepeatTolerance_s = 1e-3;

 private:
  void readHeader(int nodes);
  bool readLine();
  /// The next row, or whether it repeats the one before.
  bool readRow(LogRow& row, bool& repeat);
  [[noreturn]] void fail(const std::string& column, const std::string& message) const;
  static constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();

  std::string path_;
  std::FILE* file_ = nullptr;
  std::string buf_;
  std::vector<char> chunk_ = std::vector<char>(1 << 16);
  std::size_t chunk_pos_ = 0, chunk_len_ = 0;
  bool pending_ = false;
  int line_ = 0;
  std::uintmax_t consumed_ = 0;
  std::map<std::string, std::string> meta_;
  std::vector<std::string> columns_;
  int col_t_ = -1, col_segment_ = -1, col_heater_ = -1, col_ref_ = -1, col_p_ = -1;
  std::vector<int> col_nodes_;
  std::vector<double> fields_, last_fields_;
  bool have_time_ = false;
  double last_t_s_ = 0.0;
  int last_line_ = 0;
  std::size_t repeated_ = 0;
  std::optional<double> meta_period_;
  std::map<std::string, int> meta_lines_;
};

/// Reads the rest of `reader`'s rows and hands each to `take`, in order. On a machine of two or
/// more cores the parsing runs on a thread of its own, a few thousand rows ahead of `take` (a
/// day's replay then costs about the filter's time, not the filter's and the parser's). An error
/// of the reader (an InputError naming its line) is thrown once `take` has had every row before
/// it, as a serial read would; an error of `take` stops the reading and is thrown.
void forEachRow(LogReader& reader, const std::function<void(const LogRow&)>& take);

}  // namespace tvac::analysis
