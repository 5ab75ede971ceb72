#include "analysis/log_csv.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <exception>
#include <mutex>
#include <thread>

#include "common/input_error.h"
#include "common/text_file.h"

namespace tvac::analysis {
namespace {

std::vector<std::string> splitHeader(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    std::string cell =
        line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    while (!cell.empty() && (cell.back() == ' ' || cell.back() == '\r')) cell.pop_back();
    while (!cell.empty() && cell.front() == ' ') cell.erase(cell.begin());
    out.push_back(cell);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace

LogWriter::LogWriter(const std::string& path,
                     const std::vector<std::pair<std::string, std::string>>& meta, int nodes)
    : path_(path), nodes_(nodes) {
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) {
    throw InputError(path, 0, "", std::string("cannot create the log: ") + std::strerror(errno));
  }
  std::fprintf(file_, "# %s\n", kLogFormat);
  for (const auto& [k, v] : meta) std::fprintf(file_, "# %s: %s\n", k.c_str(), v.c_str());
  std::fprintf(file_, "t_s,segment");
  for (int i = 0; i < nodes_; ++i) std::fprintf(file_, ",T%d_c", i);
  std::fprintf(file_, ",heater_w,T4_ref_c,p_kpa,T_air_sp_c,p_sp_kpa,T_air_true_c\n");
  std::fflush(file_);
}

LogWriter::~LogWriter() {
  if (file_) std::fclose(file_);
}

void LogWriter::write(const twin::TwinSample& s) {
  // A value the bench did not get (a lost frame) is an empty field.
  auto field = [this](double v) {
    if (std::isfinite(v))
      std::fprintf(file_, ",%.4f", v);
    else
      std::fputc(',', file_);
  };
  std::fprintf(file_, "%.3f,%d", s.t_s, s.segment);
  for (int i = 0; i < nodes_; ++i) field(s.node_c[i]);
  for (double v : {s.heater_w, s.reference_c, s.pressure_kpa, s.air_setpoint_c,
                   s.pressure_setpoint_kpa, s.air_true_c})
    field(v);
  std::fputc('\n', file_);
  std::fflush(file_);
}

void LogWriter::close() {
  if (!file_) return;
  const bool bad = std::ferror(file_) != 0;
  const int rc = std::fclose(file_);
  file_ = nullptr;
  if (bad || rc != 0) throw InputError(path_, 0, "", "writing the log failed (disk full?)");
}

namespace {

// A field as a message shows it: at most 40 characters.
std::string shown(std::string_view field) {
  return field.size() <= 40 ? std::string(field) : std::string(field.substr(0, 40)) + "...";
}

}  // namespace

LogReader::LogReader(const std::string& path, int nodes) : path_(path) {
  checkInputFile(path, kMaxLogBytes);
  file_ = std::fopen(path.c_str(), "rb");
  if (!file_) {
    throw InputError(path, 0, "", std::string("cannot open the log: ") + std::strerror(errno));
  }
  // The destructor does not run for a constructor that throws: close the file here then.
  try {
    readHeader(nodes);
  } catch (...) {
    std::fclose(file_);
    file_ = nullptr;
    throw;
  }
}

LogReader::LogReader(std::FILE* file, std::string name, int nodes)
    : path_(std::move(name)), file_(file) {
  try {
    readHeader(nodes);
  } catch (...) {
    std::fclose(file_);
    file_ = nullptr;
    throw;
  }
}

void LogReader::readHeader(int nodes) {
  const std::string& path = path_;
  bool first = true;
  while (true) {
    if (!readLine()) throw InputError(path, line_, "", "no column header: the log is empty");
    if (!buf_.empty() && buf_[0] == '#') {
      std::string body = buf_.substr(1);
      while (!body.empty() && body.front() == ' ') body.erase(body.begin());
      if (first && body.starts_with("tvac-log/") && body != kLogFormat) {
        throw InputError(path, line_, "",
                         "unsupported log format '" + body + "'; this version reads " + kLogFormat);
      }
      const auto colon = body.find(": ");
      if (colon != std::string::npos) {
        meta_[body.substr(0, colon)] = body.substr(colon + 2);
        meta_lines_[body.substr(0, colon)] = line_;
      }
      first = false;
      continue;
    }
    if (buf_.empty()) continue;
    break;
  }
  columns_ = splitHeader(buf_);
  // Each column by its log name, or by the name `tvac-bench export` gives it (so that an export
  // of a recorded run replays as it is).
  auto find = [&](const std::string& name, const std::string& alias, bool required) {
    for (std::size_t i = 0; i < columns_.size(); ++i) {
      if (columns_[i] == name || (!alias.empty() && columns_[i] == alias))
        return static_cast<int>(i);
    }
    if (required) {
      throw InputError(path, line_, name,
                       "the header has no such column; a log needs t_s, T0_c..T" +
                           std::to_string(nodes - 1) +
                           "_c, heater_w and T4_ref_c (an export's t0_c.., reference_c do too)");
    }
    return -1;
  };
  col_t_ = find("t_s", "", true);
  col_segment_ = find("segment", "", false);
  for (int i = 0; i < nodes; ++i)
    col_nodes_.push_back(
        find("T" + std::to_string(i) + "_c", "t" + std::to_string(i) + "_c", true));
  col_heater_ = find("heater_w", "", true);
  col_ref_ = find("T4_ref_c", "reference_c", true);
  col_p_ = find("p_kpa", "pressure_kpa", false);
  fields_.resize(columns_.size());
  // As many node columns as the model has nodes: a 3-node model on a 4-node log would leave a
  // sensor out without a word.
  int node_columns = 0;
  while (true) {
    const auto name = "T" + std::to_string(node_columns) + "_c";
    const auto alias = "t" + std::to_string(node_columns) + "_c";
    if (std::find(columns_.begin(), columns_.end(), name) == columns_.end() &&
        std::find(columns_.begin(), columns_.end(), alias) == columns_.end())
      break;
    ++node_columns;
  }
  if (node_columns != nodes) {
    throw InputError(path, line_, "T" + std::to_string(std::min(nodes, node_columns)) + "_c",
                     "the log has " + std::to_string(node_columns) + " node columns (T0_c..T" +
                         std::to_string(node_columns - 1) + "_c) and the model " +
                         std::to_string(nodes) + " nodes: give a model of " +
                         std::to_string(node_columns) + " nodes (--model FILE)");
  }
  if (auto it = meta_.find("sample_period_s"); it != meta_.end()) {
    double v = kMissing;
    const auto& text = it->second;
    const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
    if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(v) ||
        !(v > 0.0)) {
      throw InputError(path, metadataLine("sample_period_s"), "sample_period_s",
                       "is '" + shown(text) +
                           "': a sample period is a positive number of seconds (it is only a "
                           "hint: delete the line and the rows' own times are used)");
    }
    meta_period_ = v;
  }
}

int LogReader::metadataLine(const std::string& key) const {
  const auto it = meta_lines_.find(key);
  return it == meta_lines_.end() ? 0 : it->second;
}

LogReader::~LogReader() {
  if (file_) std::fclose(file_);
}

bool LogReader::readLine() {
  buf_.clear();
  while (true) {
    if (chunk_pos_ == chunk_len_) {
      chunk_len_ = std::fread(chunk_.data(), 1, chunk_.size(), file_);
      chunk_pos_ = 0;
      if (chunk_len_ == 0) {
        if (std::ferror(file_)) fail("", "read error");
        if (buf_.empty() && !pending_) return false;
        break;
      }
    }
    const char* start = chunk_.data() + chunk_pos_;
    const auto avail = chunk_len_ - chunk_pos_;
    const char* nl = static_cast<const char*>(std::memchr(start, '\n', avail));
    if (nl) {
      buf_.append(start, static_cast<std::size_t>(nl - start));
      chunk_pos_ += static_cast<std::size_t>(nl - start) + 1;
      break;
    }
    buf_.append(start, avail);
    chunk_pos_ = chunk_len_;
    pending_ = true;
    if (buf_.size() > kMaxLogLine) {
      ++line_;
      fail("", "a line longer than " + std::to_string(kMaxLogLine) +
                   " bytes: not a tvac-log (or a line end is missing)");
    }
  }
  pending_ = false;
  consumed_ += buf_.size() + 1;
  if (buf_.size() > kMaxLogLine) {
    ++line_;
    fail("", "a line longer than " + std::to_string(kMaxLogLine) +
                 " bytes: not a tvac-log (or a line end is missing)");
  }
  if (!buf_.empty() && buf_.back() == '\r') buf_.pop_back();
  // A UTF-8 byte order mark (what some spreadsheets write first) is not part of the text.
  if (line_ == 0 && buf_.starts_with("\xEF\xBB\xBF")) buf_.erase(0, 3);
  ++line_;
  return true;
}

void LogReader::fail(const std::string& column, const std::string& message) const {
  throw InputError(path_, line_, column, message);
}

bool LogReader::next(LogRow& row) {
  bool repeat = false;
  while (readRow(row, repeat)) {
    if (!repeat) return true;
    ++repeated_;
  }
  return false;
}

bool LogReader::readRow(LogRow& row, bool& repeat) {
  repeat = false;
  do {
    if (!readLine()) return false;
  } while (buf_.empty() || buf_[0] == '#');
  const char* p = buf_.data();
  const char* end = p + buf_.size();
  std::size_t col = 0;
  while (true) {
    if (col >= columns_.size())
      fail("", "more fields than the header's " + std::to_string(columns_.size()) + " columns");
    while (p < end && *p == ' ') ++p;
    double v = kMissing;
    if (p == end || *p == ',') {
      // An empty field: a missing value.
    } else {
      auto r = std::from_chars(p, end, v);
      if (r.ec != std::errc()) {
        fail(columns_[col], "not a number: '" +
                                shown(std::string_view(p, std::find(p, end, ',') - p)) +
                                "' (a missing value is an empty field or nan)");
      }
      if (std::isinf(v))
        fail(columns_[col], "not a finite number: '" + shown(std::string_view(p, r.ptr - p)) + "'");
      p = r.ptr;
    }
    fields_[col] = v;
    while (p < end && *p == ' ') ++p;
    ++col;
    if (p == end) break;
    if (*p != ',') fail(columns_[col - 1], "unexpected text after the number");
    ++p;
  }
  if (col != columns_.size()) {
    fail("", std::to_string(col) + " fields where the header has " +
                 std::to_string(columns_.size()) + " columns (a truncated line?)");
  }
  row.t_s = fields_[col_t_];
  if (!std::isfinite(row.t_s)) fail(columns_[col_t_], "the time is missing: every row needs one");
  if (have_time_ && row.t_s <= last_t_s_ + kRepeatTolerance_s &&
      row.t_s >= last_t_s_ - kRepeatTolerance_s) {
    // The same row again (a logger's double write): dropped, counted. Otherwise two rows at one
    // time: which is right cannot be told.
    bool same = true;
    for (std::size_t i = 0; i < fields_.size() && same; ++i) {
      if (static_cast<int>(i) == col_t_) continue;
      const double a = fields_[i], b = last_fields_[i];
      same = a == b || (std::isnan(a) && std::isnan(b));
    }
    if (same) {
      repeat = true;
      return true;
    }
    fail(columns_[col_t_], "two different rows at " + std::to_string(row.t_s) +
                               " s (this one and line " + std::to_string(last_line_) +
                               "): which is right cannot be told; remove one");
  }
  if (have_time_ && !(row.t_s > last_t_s_)) {
    fail(columns_[col_t_], "time " + std::to_string(row.t_s) + " s goes back (line " +
                               std::to_string(last_line_) + " has " + std::to_string(last_t_s_) +
                               " s): rows must be in time order");
  }
  last_fields_ = fields_;
  last_line_ = line_;
  have_time_ = true;
  last_t_s_ = row.t_s;
  row.segment = 0;
  if (col_segment_ >= 0) {
    const double seg = fields_[col_segment_];
    if (!(seg >= 0.0 && seg <= kMaxSegment) || seg != std::floor(seg)) {
      fail(columns_[col_segment_], "a segment is a whole number in [0, " +
                                       std::to_string(kMaxSegment) + "], got " +
                                       std::to_string(seg));
    }
    row.segment = static_cast<int>(seg);
  }
  row.node_c.resize(col_nodes_.size());
  for (std::size_t i = 0; i < col_nodes_.size(); ++i) row.node_c[i] = fields_[col_nodes_[i]];
  row.heater_w = fields_[col_heater_];
  row.reference_c = fields_[col_ref_];
  if (col_p_ >= 0) row.pressure_kpa = fields_[col_p_];
  return true;
}

void forEachRow(LogReader& reader, const std::function<void(const LogRow&)>& take) {
  if (std::thread::hardware_concurrency() < 2) {
    LogRow row;
    while (reader.next(row)) take(row);
    return;
  }
  // A ring of batches: the parser fills batch `produced % kBatches` while `take` empties batch
  // `consumed % kBatches`; the parser never gets more than kBatches ahead.
  constexpr std::size_t kBatch = 2048, kBatches = 4;
  struct Batch {
    std::vector<LogRow> rows = std::vector<LogRow>(kBatch);
    std::size_t n = 0;
  };
  std::array<Batch, kBatches> ring;
  std::mutex mu;
  std::condition_variable cv;
  std::size_t produced = 0, consumed = 0;
  bool done = false, stop = false;
  std::exception_ptr error;
  std::thread parser([&] {
    for (;;) {
      {
        std::unique_lock lock(mu);
        cv.wait(lock, [&] { return stop || produced - consumed < kBatches; });
        if (stop) return;
      }
      Batch& b = ring[produced % kBatches];
      b.n = 0;
      std::exception_ptr failed;
      try {
        while (b.n < kBatch && reader.next(b.rows[b.n])) ++b.n;
      } catch (...) {
        failed = std::current_exception();  // the rows before it still go to `take`
      }
      const bool end = failed || b.n < kBatch;
      {
        std::lock_guard lock(mu);
        ++produced;
        error = failed;
        done = end;
      }
      cv.notify_all();
      if (end) return;
    }
  });
  // However `take` ends, the parser is stopped and joined before the ring goes.
  struct Join {
    std::thread& t;
    std::mutex& mu;
    std::condition_variable& cv;
    bool& stop;
    ~Join() {
      {
        std::lock_guard lock(mu);
        stop = true;
      }
      cv.notify_all();
      t.join();
    }
  } join{parser, mu, cv, stop};
  for (;;) {
    const Batch* b = nullptr;
    {
      std::unique_lock lock(mu);
      cv.wait(lock, [&] { return produced > consumed || done; });
      if (produced == consumed) break;
      b = &ring[consumed % kBatches];
    }
    for (std::size_t i = 0; i < b->n; ++i) take(b->rows[i]);
    {
      std::lock_guard lock(mu);
      ++consumed;
    }
    cv.notify_all();
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace tvac::analysis
