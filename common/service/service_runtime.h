#pragma once
// What every service's main() needs around its core: the common command-line flags, config
// loading with clear errors, the logger, the participant, the health publisher and the
// readiness line. Services keep their main() to: parse, load, validate, Create, run.
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "core/config.h"
#include <atomic>

#include "core/counters.h"
#include "core/service_context.h"
#include "core/ownership.h"
#include "core/rate_limited_log.h"
#include "dds/endpoint.h"
#include "dds/health_publisher.h"
#include "dds/validate.h"
#include "dds/participant.h"
#include "mnemo/config/service.pb.h"
#include "ros2/mirrors.h"

namespace mnemo {

/// Exit codes shared by services and tools.
enum ExitCode : int { kExitOk = 0, kExitFailure = 1, kExitConfigError = 2 };

struct ServiceArgs {
  std::string config_path;
  std::vector<std::string> overrides;  ///< --set a.b=c
  std::optional<int> domain_id;        ///< --domain, shortcut for --set service.dds.domain_id=N
  std::string log_level;               ///< --log-level, shortcut for service.log.level
};

/// Adds --config, --set, --domain and --log-level to `app`.
void AddServiceFlags(CLI::App& app, ServiceArgs* args);

/// Loads `config` (a service config whose field 1 is `ServiceOptions service`) from the file and
/// flags, and validates its ServiceOptions. False with `error` naming file, line and field.
bool LoadServiceConfig(const ServiceArgs& args, google::protobuf::Message* config, ConfigLoader* loader,
                       ConfigError* error);

/// Checks the common options; the error names the field under `prefix` (e.g. "service").
bool ValidateServiceOptions(const config::ServiceOptions& options, const google::protobuf::Message& root,
                            const ConfigLoader& loader, const std::string& prefix, ConfigError* error);

/// A sample's robot id as a std::string (a bounded IDL string is a fastcdr fixed_string).
template <class M>
std::string RobotOf(const M& m) {
  if constexpr (std::is_same_v<std::decay_t<decltype(m.robot_id())>, std::string>) {
    return m.robot_id();
  } else {
    return m.robot_id().to_string();
  }
}

/// Whether a message type carries a robot id (every per-robot topic's does).
template <class M, class = void>
struct HasRobotId : std::false_type {};
template <class M>
struct HasRobotId<M, std::void_t<decltype(std::declval<const M&>().robot_id())>> : std::true_type {};

class ServiceRuntime {
 public:
  /// Makes the logger `service`, the participant (held to `endpoints`, the service's declared
  /// topics) and the health publisher. nullptr with `error`.
  static std::unique_ptr<ServiceRuntime> Create(const std::string& service, const config::ServiceOptions& options,
                                                const dds::Endpoints& endpoints, std::string* error);
  ~ServiceRuntime();

  dds::Participant& participant() { return *participant_; }
  Counters& counters() { return context_->counters(); }
  spdlog::logger& log() { return *logger_; }
  std::shared_ptr<spdlog::logger> logger() { return logger_; }
  /// What the service's DDS-free core is given: these counters and logger, and last errors that
  /// go to the health publisher.
  ServiceContext& context() { return *context_; }
  dds::HealthPublisher& health() { return *health_; }

  /// A rejected input (ServiceContext::Reject): counted, the health's last error, logged at a
  /// bounded rate.
  void Reject(const std::string& counter, const std::string& what, const std::string& why) {
    context_->Reject(counter, what, why);
  }

  /// A reader whose samples pass the shared validation layer (dds/validate.h) before
  /// `on_valid` sees them; a refused sample is counted as "rejected/<topic>/<field>" (the
  /// reason's first word names the field) and in inputs_rejected, kept as the last error and
  /// logged at a bounded rate. nullptr with `error` when the reader cannot be made.
  /// A sample from a writer bound to another robot (BoundTo) is refused as "foreign/<topic>".
  template <class PubSubType, class F>
  std::unique_ptr<dds::Reader<PubSubType>> Subscribe(const dds::TopicSpec& topic, F on_valid, std::string* error,
                                                     const eprosima::fastdds::dds::DataReaderQos* qos = nullptr) {
    return SubscribeWithMeta<PubSubType>(
        topic, [on_valid](const typename PubSubType::type& m, const dds::SampleMeta&) { on_valid(m); }, error, qos);
  }

  /// As Subscribe, with who wrote each sample (SampleMeta::writer), for ownership checks.
  template <class PubSubType, class F>
  std::unique_ptr<dds::Reader<PubSubType>> SubscribeWithMeta(const dds::TopicSpec& topic, F on_valid, std::string* error,
                                                             const eprosima::fastdds::dds::DataReaderQos* qos = nullptr) {
    return dds::Reader<PubSubType>::CreateWithMeta(
        participant(), topic,
        [this, topic, on_valid](const typename PubSubType::type& m, const dds::SampleMeta& meta) {
          if (Admits(topic, m, meta)) on_valid(m, meta);
        },
        error, qos);
  }

  /// As SubscribeWithMeta, for a plain type taken by loan (dds::LoanReader, data-sharing on this
  /// host): `decode(sample, &message, &why)` copies out of the loan what the service keeps, as a
  /// `Message`, and the loan goes back; the message is then checked and bound like any other
  /// sample and given to `on_valid(message&, meta)`, which may move from it. A decode that fails
  /// is counted as "rejected/<topic>/decode" and logged.
  template <class PubSubType, class Message, class D, class F>
  std::unique_ptr<dds::LoanReader<PubSubType, std::pair<Message, dds::SampleMeta>>> SubscribeLent(
      const dds::TopicSpec& topic, D decode, F on_valid, std::string* error) {
    using Item = std::pair<Message, dds::SampleMeta>;
    return dds::LoanReader<PubSubType, Item>::Create(
        participant(), topic,
        [this, topic, decode](const typename PubSubType::type& lent, const dds::SampleMeta& meta) -> std::optional<Item> {
          std::optional<Item> item(std::in_place);
          std::string why;
          if (!decode(lent, &item->first, &why)) {
            Reject("rejected/" + std::string(topic.name) + "/decode", std::string(topic.name) + " sample", why);
            return std::nullopt;
          }
          item->second = meta;
          return item;
        },
        [this, topic, on_valid](Item&& item) {
          if (Admits(topic, item.first, item.second)) on_valid(item.first, item.second);
        },
        error);
  }

  /// What every subscription checks of a sample before the service sees it: its fields
  /// (dds::Check; a refusal counted as "rejected/<topic>/<first word of why>") and, for per-robot
  /// types, the writer's binding (BoundTo).
  template <class M>
  bool Admits(const dds::TopicSpec& topic, const M& m, const dds::SampleMeta& meta) {
    const std::string why = dds::Check(m);
    if (!why.empty()) {
      Reject("rejected/" + std::string(topic.name) + "/" + why.substr(0, why.find(' ')), std::string(topic.name) + " sample", why);
      return false;
    }
    if constexpr (HasRobotId<M>::value) {
      if (!BoundTo(topic.name, meta.writer, RobotOf(m))) return false;
    }
    return true;
  }

  /// Whether `writer` may speak for `robot` by its binding: a writer in a robot's partition
  /// (Participant::WriterRobot; with DDS-Security its permissions allow a robot's identity no
  /// other) speaks for that robot only. Another robot's sample from it is counted as
  /// "foreign/<topic>" and logged. An unbound writer, or an empty `robot`, passes: ownership
  /// (FromOwner, Owns) decides among those.
  bool BoundTo(std::string_view topic_name, const std::string& writer, const std::string& robot) {
    if (robot.empty()) return true;
    const std::string bound = participant().WriterRobot(writer);
    if (bound.empty() || bound == robot) return true;
    const std::string topic(topic_name);
    Reject("foreign/" + topic, topic + " sample for " + robot,
           "written by writer " + writer.substr(0, 12) + "... in robot " + bound + "'s partition: a robot's identity speaks for it only");
    return false;
  }

  /// A reader of per-robot samples that takes each robot's from one writer only: the first to
  /// speak for the robot, its restart (a handover), or a successor once it is gone (Owns). Others
  /// are refused and counted as "foreign/<topic>". `on_owned(m, took_over)` sees the rest;
  /// `took_over` is true for the first sample of a new owner (its versions start again).
  template <class PubSubType, class F>
  std::unique_ptr<dds::Reader<PubSubType>> SubscribeOwned(const dds::TopicSpec& topic, F on_owned, std::string* error,
                                                          const eprosima::fastdds::dds::DataReaderQos* qos = nullptr) {
    // Lives as long as the reader's callback, which holds it; the reader is set once made.
    struct Owners {
      std::mutex mutex;  // Fast DDS may call one reader's listener from more than one thread
      Ownership table;
      std::atomic<const dds::ReaderBase*> reader{nullptr};
    };
    auto owners = std::make_shared<Owners>();
    auto r = SubscribeWithMeta<PubSubType>(
        topic,
        [this, topic, owners, on_owned](const typename PubSubType::type& m, const dds::SampleMeta& meta) {
          bool took_over = false;
          {
            std::lock_guard<std::mutex> lock(owners->mutex);
            if (!Owns(owners->table, owners->reader, topic.name, RobotOf(m), meta.writer, &took_over)) return;
          }
          on_owned(m, took_over);
        },
        error, qos);
    if (r) owners->reader = r.get();
    return r;
  }

  /// Ownership of per-robot state (core/ownership.h): true when `writer` may speak for `key` on
  /// `topic`. A foreign sample is counted as "foreign/<topic>" (and in inputs_rejected) and
  /// logged. `reader` tells whether the current owner's writer is still matched (null while the
  /// reader is being made: the owner counts as alive). `took_over` is set when `writer` just
  /// replaced an owner that is gone (its versions start again).
  bool Owns(Ownership& table, const std::atomic<const dds::ReaderBase*>& reader, std::string_view topic_name,
            const std::string& key, const std::string& writer, bool* took_over = nullptr) {
    const std::string topic(topic_name);
    const auto verdict = table.Check(
        key, writer,
        [&](const std::string& owner) {
          const dds::ReaderBase* r = reader.load();
          return !r || r->WriterMatched(owner);
        },
        [&](const std::string& successor, const std::string& owner) { return participant().Supersedes(successor, owner); });
    if (took_over) *took_over = verdict == Ownership::Verdict::kNewOwner || verdict == Ownership::Verdict::kHandover;
    return Ruled(verdict, topic, key, "writer " + writer.substr(0, 12), "the owner of " + key + " (still alive)");
  }

  /// Per-robot ownership by process, shared by the topics one process writes for a robot (e.g.
  /// a camera_source's map, results and verdicts): FromOwner.
  struct ProcessOwnership {
    std::mutex mutex;  // the readers of several topics share it
    Ownership table;   // robot -> participant prefix (24 hex digits)
  };
  /// As Owns, by process rather than by writer: true when `writer`'s participant may speak for
  /// `key` on `topic`. The first process to speak for the key on any topic sharing `owners` owns
  /// it; its restart on the same host takes over at once, and any other once it left the domain.
  /// A sample from another process is counted as "foreign/<topic>" and logged; `owner_role`
  /// names the owner in the message ("the camera_source that judges robot_0"). A non-empty
  /// `may_not_claim` says why this sample cannot make its process the owner (the trainer's
  /// records: not of an episode it handed out); it is then taken only from the current owner.
  bool FromOwner(ProcessOwnership& owners, std::string_view topic_name, const std::string& key, const std::string& writer,
                 const std::string& owner_role, const std::string& may_not_claim = "") {
    const std::string topic(topic_name);
    const std::string process = writer.substr(0, 24);
    Ownership::Verdict verdict = Ownership::Verdict::kForeign;
    bool claim_refused = false;
    {
      std::lock_guard<std::mutex> lock(owners.mutex);
      claim_refused = !may_not_claim.empty() && !owners.table.Owns(key, process);
      if (!claim_refused) {
        verdict = owners.table.Check(
            key, process, [&](const std::string& owner) { return participant().Present(owner); },
            [&](const std::string& successor, const std::string& owner) { return participant().Supersedes(successor, owner); });
      }
    }
    if (claim_refused) {
      counters().Add("claims_refused/" + topic);
      Reject("foreign/" + topic, topic + " sample for " + key,
             "written by process " + process.substr(0, 12) + "..., which is not " + owner_role + " and may not become it: " +
                 may_not_claim);
      return false;
    }
    return Ruled(verdict, topic, key, "process " + process.substr(0, 12), owner_role + " (still on the domain)");
  }

  /// Marks the service RUNNING and prints "mnemo-ready <service> domain=<id>" on stdout: the line
  /// launchers and system tests wait for.
  void AnnounceReady();

 private:
  /// Owns' and FromOwner's verdict, counted and logged: a handover as "handovers/<topic>", a
  /// foreign sample as "foreign/<topic>" (false). `who` is the sender ("writer 0f1e..."),
  /// `owner` whom the key belongs to.
  bool Ruled(Ownership::Verdict verdict, const std::string& topic, const std::string& key, const std::string& who,
             const std::string& owner) {
    if (verdict == Ownership::Verdict::kHandover) {
      counters().Add("handovers/" + topic);
      log().info("{}: {} restarted: its new {}... takes over at once", topic, key, who);
    }
    if (verdict != Ownership::Verdict::kForeign) return true;
    Reject("foreign/" + topic, topic + " sample for " + key, "written by " + who + "..., not by " + owner);
    return false;
  }

  ServiceRuntime() = default;
  std::string service_;
  std::shared_ptr<spdlog::logger> logger_;
  std::unique_ptr<ServiceContext> context_;  // before health_: it publishes these counters
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::HealthPublisher> health_;
  std::unique_ptr<ros2::DiagnosticsMirror> diagnostics_;  // ROS 2 mode: health on /diagnostics
  std::atomic<bool> health_file_failed_{false};          // logged once
  void WriteHealthFile(const std::string& path, const msg::Health& h);
};

}  // namespace mnemo
