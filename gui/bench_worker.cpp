#include "gui/bench_worker.h"

#include <QMetaObject>
#include <sstream>
#include <streambuf>

namespace tvac::gui {
namespace {

/// An output stream that hands each complete line to a callback (the run's text output).
class LineBuf : public std::streambuf {
 public:
  explicit LineBuf(std::function<void(const std::string&)> sink) : sink_(std::move(sink)) {}
  ~LineBuf() override {
    if (!line_.empty()) sink_(line_);
  }

 protected:
  int_type overflow(int_type c) override {
    if (c == traits_type::eof()) return c;
    const char ch = traits_type::to_char_type(c);
    if (ch == '\n' || ch == '\r') {
      if (!line_.empty()) sink_(line_);
      line_.clear();
    } else {
      line_ += ch;
    }
    return c;
  }

 private:
  std::function<void(const std::string&)> sink_;
  std::string line_;
};

}  // namespace

RunWorker::RunWorker(QObject* parent) : QObject(parent) {}

RunWorker::~RunWorker() {
  abort();
  join();
}

void RunWorker::join() {
  if (thread_.joinable()) thread_.join();
}

void RunWorker::abort() {
  // A second abort while the safe state is being retried stops the retries.
  if (control_.abort.load()) control_.give_up = true;
  control_.abort_reason = "operator abort (window)";
  {
    std::lock_guard lock(pending_mutex_);  // a run waiting for the window sees it
    control_.abort = true;
  }
  pending_cv_.notify_all();
}

bool RunWorker::start(const bench::RunOptions& base) {
  if (running_) return false;
  join();
  control_.abort = false;
  control_.give_up = false;
  control_.pause = false;
  running_ = true;
  bench::RunOptions o = base;
  o.progress_line = false;
  const bool lockstep = o.simulate && o.timing.lockstep;
  o.on_progress = [this, lockstep](const bench::Progress& p) { deliverProgress(p, lockstep); };
  o.on_event = [this](const bench::RunEvent& e) {
    QMetaObject::invokeMethod(
        this, [this, e] { emit event(e); }, Qt::QueuedConnection);
  };
  thread_ = std::thread([this, o] {
    int code = 1;
    QString message;
    {
      LineBuf buf([this](const std::string& line) {
        const QString text = QString::fromStdString(line);
        QMetaObject::invokeMethod(
            this, [this, text] { emit logLine(text); }, Qt::QueuedConnection);
      });
      std::ostream out(&buf);
      try {
        code = bench::runCampaign(o, control_, out);
      } catch (const std::exception& e) {
        code = 3;
        message = QString::fromStdString(e.what());
      }
    }
    running_ = false;
    QMetaObject::invokeMethod(
        this, [this, code, message] { emit finished(code, message); }, Qt::QueuedConnection);
  });
  return true;
}

void RunWorker::deliverProgress(const bench::Progress& p, bool lockstep) {
  constexpr int kLockstepAhead = 2, kRealTimeBacklog = 16;
  {
    std::unique_lock lock(pending_mutex_);
    if (lockstep) {
      pending_cv_.wait(lock, [&] { return pending_ < kLockstepAhead || control_.abort.load(); });
    } else if (pending_ >= kRealTimeBacklog) {
      return;
    }
    ++pending_;
  }
  QMetaObject::invokeMethod(
      this,
      [this, p] {
        emit progress(p);
        {
          std::lock_guard lock(pending_mutex_);
          --pending_;
        }
        pending_cv_.notify_all();
      },
      Qt::QueuedConnection);
}

SessionWorker::SessionWorker(QObject* parent) : QObject(parent), thread_([this] { loop(); }) {}

SessionWorker::~SessionWorker() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void SessionWorker::post(std::function<void()> job) {
  {
    std::lock_guard lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  cv_.notify_all();
}

void SessionWorker::loop() {
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [this] { return stop_ || !jobs_.empty(); });
      if (stop_) break;
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    try {
      job();
    } catch (const std::exception& e) {
      const QString text = QString::fromStdString(e.what());
      QMetaObject::invokeMethod(
          this, [this, text] { emit failed(text); }, Qt::QueuedConnection);
    }
  }
  session_.reset();  // closes the instruments and stops the simulators on this thread
}

void SessionWorker::connectInstruments(const campaign::Campaign& c,
                                       const bench::StartSimulators& start_simulators) {
  post([this, c, start_simulators] {
    session_.reset();
    session_ = std::make_unique<bench::InstrumentSession>(c, start_simulators, 1.0);
    connected_ = true;
    auto st = session_->connect();
    QMetaObject::invokeMethod(
        this, [this, st] { emit statuses(st); }, Qt::QueuedConnection);
  });
}

void SessionWorker::poll() {
  if (poll_pending_.exchange(true)) return;
  post([this] {
    poll_pending_ = false;
    if (!session_) return;
    auto st = session_->poll();
    QMetaObject::invokeMethod(
        this, [this, st] { emit statuses(st); }, Qt::QueuedConnection);
  });
}

void SessionWorker::disconnectInstruments() {
  post([this] {
    if (!session_) return;
    auto st = session_->disconnect();
    session_.reset();
    connected_ = false;
    QMetaObject::invokeMethod(
        this, [this, st] { emit statuses(st); }, Qt::QueuedConnection);
  });
}

}  // namespace tvac::gui
