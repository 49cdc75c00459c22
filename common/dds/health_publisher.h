#pragma once
// Publishes the process's health (state, version, counters, last error) on mnemo/health every
// period, from its own thread, until destroyed. The monitor (`mnemo health`) reads these.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

#include "core/counters.h"
#include "dds/endpoint.h"
#include "mnemo/msg/healthPubSubTypes.h"

namespace mnemo::dds {

/// The value of counter `name` in a health sample; `missing` when the sample has none.
int64_t CounterIn(const msg::Health& health, std::string_view name, int64_t missing = 0);

class HealthPublisher {
 public:
  /// `counters` is borrowed and must outlive the publisher. Instance name: "<service>@<host>:<pid>"
  /// when `instance` is empty.
  static std::unique_ptr<HealthPublisher> Create(Participant& participant, const std::string& service,
                                                 const std::string& instance, const Counters* counters,
                                                 std::chrono::milliseconds period, std::string* error);
  /// Publishes a last SERVICE_STOPPING sample and stops the thread.
  ~HealthPublisher();

  void SetState(msg::ServiceState state);
  void SetLastError(const std::string& error);
  /// The robot this process is (camera_source): how the trainer discovers its rollout workers.
  void SetRobotId(const std::string& robot_id);
  const std::string& instance() const { return instance_; }
  /// Publishes now (also done every period).
  void PublishNow();
  /// Also hands every sample published from now on to `sink` (ROS 2 mode's /diagnostics), one
  /// call at a time, on the publishing thread. Empty: none.
  void SetSink(std::function<void(const msg::Health&)> sink);

 private:
  HealthPublisher() = default;
  void Loop();

  std::unique_ptr<Writer<msg::HealthPubSubType>> writer_;
  std::string service_;
  std::string instance_;
  const Counters* counters_ = nullptr;
  std::chrono::milliseconds period_{1000};
  std::chrono::steady_clock::time_point started_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  msg::ServiceState state_ = msg::SERVICE_STARTING;
  std::string last_error_;
  std::string robot_id_;
  std::mutex sink_mutex_;  // one sample at a time into the sink; not mutex_, which SetState holds
  std::function<void(const msg::Health&)> sink_;
  std::thread thread_;
};

}  // namespace mnemo::dds
