#include "bench/link.h"

namespace tvac::bench {

void Mailbox::push(Role role, std::function<void()> delivery) {
  {
    std::lock_guard lock(mutex_);
    queues_[role].push_back(std::move(delivery));
  }
  arrived_.notify_all();
}

void Mailbox::deliver(Role role) {
  for (;;) {
    std::function<void()> next;
    {
      std::lock_guard lock(mutex_);
      if (queues_[role].empty()) return;
      next = std::move(queues_[role].front());
      queues_[role].pop_front();
    }
    next();  // outside the lock: a delivery may post the next job
  }
}

void Mailbox::deliverAll() {
  for (const Role role : kRoles) deliver(role);
}

bool Mailbox::waitFor(Role role, std::chrono::steady_clock::time_point deadline) {
  std::unique_lock lock(mutex_);
  return arrived_.wait_until(lock, deadline, [&] { return !queues_[role].empty(); });
}

Link::Link(Role role, drivers::Instrument& device, Mailbox& mailbox, std::function<Stamp()> stamp)
    : role_(role),
      device_(device),
      mailbox_(mailbox),
      stamp_(std::move(stamp)),
      snapshot_(DeviceSnapshot::of(device)) {}

Link::~Link() {
  worker_.setIdleTask({});  // no stream once the run is done with the link
}

DeviceSnapshot Link::snapshot() const {
  std::lock_guard lock(snapshot_mutex_);
  return snapshot_;
}

void Link::takeSnapshot() {
  auto s = DeviceSnapshot::of(device_);
  std::lock_guard lock(snapshot_mutex_);
  snapshot_ = std::move(s);
}

}  // namespace tvac::bench
