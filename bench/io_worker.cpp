#include "bench/io_worker.h"

namespace tvac::bench {

IoWorker::IoWorker() : thread_([this] { loop(); }) {}

IoWorker::~IoWorker() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    jobs_.clear();
  }
  wake_.notify_all();
  thread_.join();
}

void IoWorker::post(std::function<void()> job) {
  {
    std::lock_guard lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  wake_.notify_all();
}

void IoWorker::setIdleTask(std::function<bool()> task) {
  {
    std::lock_guard lock(mutex_);
    idle_ = std::move(task);
  }
  wake_.notify_all();
}

bool IoWorker::drain(std::optional<std::chrono::steady_clock::time_point> deadline) {
  std::unique_lock lock(mutex_);
  auto drained = [&] { return jobs_.empty() && running_ == 0; };
  if (!deadline) {
    done_.wait(lock, drained);
    return true;
  }
  return done_.wait_until(lock, *deadline, drained);
}

std::size_t IoWorker::pending() const {
  std::lock_guard lock(mutex_);
  return jobs_.size() + running_;
}

void IoWorker::loop() {
  std::unique_lock lock(mutex_);
  bool idle_found_nothing = false;
  while (!stop_) {
    if (!jobs_.empty()) {
      auto job = std::move(jobs_.front());
      jobs_.pop_front();
      ++running_;
      lock.unlock();
      job();
      lock.lock();
      --running_;
      if (jobs_.empty()) done_.notify_all();
      idle_found_nothing = false;
      continue;
    }
    if (idle_ && !idle_found_nothing) {
      auto task = idle_;
      lock.unlock();
      const bool found = task();
      lock.lock();
      idle_found_nothing = !found;
      continue;
    }
    // Nothing to do: wait for a job, or (with an idle task that found nothing) a little while.
    if (idle_) {
      wake_.wait_for(lock, std::chrono::milliseconds(20));
    } else {
      wake_.wait(lock);
    }
    idle_found_nothing = false;
  }
}

}  // namespace tvac::bench
