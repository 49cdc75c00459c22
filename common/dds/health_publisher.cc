#include "dds/health_publisher.h"

#include <unistd.h>

#include "core/version.h"
#include "dds/convert.h"

namespace mnemo::dds {

int64_t CounterIn(const msg::Health& health, std::string_view name, int64_t missing) {
  for (const auto& c : health.counters()) {
    if (c.name() == name) return c.value();
  }
  return missing;
}

std::unique_ptr<HealthPublisher> HealthPublisher::Create(Participant& participant, const std::string& service,
                                                         const std::string& instance, const Counters* counters,
                                                         std::chrono::milliseconds period, std::string* error) {
  std::unique_ptr<HealthPublisher> h(new HealthPublisher());
  h->writer_ = Writer<msg::HealthPubSubType>::Create(participant, topics::kHealth, error);
  if (!h->writer_) return nullptr;
  h->service_ = service;
  if (instance.empty()) {
    char host[256] = {0};
    gethostname(host, sizeof(host) - 1);
    h->instance_ = service + "@" + host + ":" + std::to_string(getpid());
  } else {
    h->instance_ = instance;
  }
  h->counters_ = counters;
  h->period_ = period;
  h->started_ = std::chrono::steady_clock::now();
  h->thread_ = std::thread(&HealthPublisher::Loop, h.get());
  return h;
}

HealthPublisher::~HealthPublisher() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    state_ = msg::SERVICE_STOPPING;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  PublishNow();
}

void HealthPublisher::SetState(msg::ServiceState state) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    state_ = state;
  }
  PublishNow();
}

void HealthPublisher::SetLastError(const std::string& error) {
  std::lock_guard<std::mutex> lock(mutex_);
  last_error_ = error;
}

void HealthPublisher::SetRobotId(const std::string& robot_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  robot_id_ = robot_id;
}

void HealthPublisher::PublishNow() {
  msg::Health h;
  h.service(service_);
  h.instance(instance_);
  h.version(VersionString());
  h.stamp(NowTime());
  h.uptime_s(std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    h.state(state_);
    h.last_error(last_error_);
    h.robot_id(robot_id_);
  }
  if (counters_) {
    for (const auto& [name, value] : counters_->Snapshot()) {
      msg::Counter c;
      c.name(name);
      c.value(value);
      h.counters().push_back(c);
    }
  }
  writer_->Write(h);
  std::lock_guard<std::mutex> lock(sink_mutex_);
  if (sink_) sink_(h);
}

void HealthPublisher::SetSink(std::function<void(const msg::Health&)> sink) {
  std::lock_guard<std::mutex> lock(sink_mutex_);
  sink_ = std::move(sink);
}

void HealthPublisher::Loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    lock.unlock();
    PublishNow();
    lock.lock();
    cv_.wait_for(lock, period_, [this] { return stop_; });
  }
}

}  // namespace mnemo::dds
