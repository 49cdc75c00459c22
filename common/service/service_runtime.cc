#include "service/service_runtime.h"

#include <cstdio>

#include <google/protobuf/descriptor.h>

#include "core/logging.h"

namespace mnemo {

void AddServiceFlags(CLI::App& app, ServiceArgs* args) {
  app.add_option("-c,--config", args->config_path, "config file (protobuf text format)")->check(CLI::ExistingFile);
  app.add_option("--set", args->overrides, "override a config field: field.path=value (repeatable)");
  app.add_option("--domain", args->domain_id, "DDS domain id (service.dds.domain_id)");
  app.add_option("--log-level", args->log_level, "trace|debug|info|warn|error (service.log.level)");
}

bool LoadServiceConfig(const ServiceArgs& args, google::protobuf::Message* config, ConfigLoader* loader,
                       ConfigError* error) {
  std::vector<std::string> overrides = args.overrides;
  if (args.domain_id) overrides.push_back("service.dds.domain_id=" + std::to_string(*args.domain_id));
  if (!args.log_level.empty()) overrides.push_back("service.log.level=" + args.log_level);
  if (!loader->Load(args.config_path, overrides, config, error)) return false;
  const auto* field = config->GetDescriptor()->FindFieldByNumber(1);
  if (!field || field->message_type() != config::ServiceOptions::descriptor()) {
    *error = ConfigError{args.config_path, 0, 0, "", "config message has no ServiceOptions as field 1"};
    return false;
  }
  const auto& service = static_cast<const config::ServiceOptions&>(config->GetReflection()->GetMessage(*config, field));
  return ValidateServiceOptions(service, *config, *loader, field->name(), error);
}

bool ValidateServiceOptions(const config::ServiceOptions& o, const google::protobuf::Message& root,
                            const ConfigLoader& loader, const std::string& prefix, ConfigError* error) {
  // Fast DDS derives UDP ports from the domain id; above 232 they overflow 65535.
  if (o.dds().domain_id() < 0 || o.dds().domain_id() > 232) {
    *error = loader.ErrorAt(root, prefix + ".dds.domain_id", "must be in [0, 232], got " + std::to_string(o.dds().domain_id()));
    return false;
  }
  spdlog::level::level_enum lvl;
  if (!ParseLogLevel(o.log().level(), &lvl)) {
    *error = loader.ErrorAt(root, prefix + ".log.level", "unknown level '" + o.log().level() + "'");
    return false;
  }
  const double lease = o.dds().lease_duration_s();
  if (!(lease == 0 || (lease >= 0.5 && lease <= 3600))) {
    *error = loader.ErrorAt(root, prefix + ".dds.lease_duration_s", "must be 0 (the profile's) or in [0.5, 3600] seconds");
    return false;
  }
  if (!(o.health_period_s() > 0.0 && o.health_period_s() <= 60.0)) {
    *error = loader.ErrorAt(root, prefix + ".health_period_s", "must be in (0, 60] seconds");
    return false;
  }
  return true;
}

std::unique_ptr<ServiceRuntime> ServiceRuntime::Create(const std::string& service, const config::ServiceOptions& options,
                                                       const dds::Endpoints& endpoints, std::string* error) {
  std::unique_ptr<ServiceRuntime> rt(new ServiceRuntime());
  rt->service_ = service;
  rt->logger_ = MakeLogger(service, options.log().level(), error);
  if (!rt->logger_) return nullptr;
  rt->context_ = std::make_unique<ServiceContext>(rt->logger_);
  dds::ParticipantOptions po;
  po.domain_id = options.dds().domain_id();
  po.profiles_file = options.dds().profiles_file();
  po.profile = options.dds().participant_profile();
  po.lease_duration_s = options.dds().lease_duration_s();
  po.statistics = options.dds().statistics();
  po.frames_partition = options.dds().frames_partition();
  po.security_keystore = options.dds().security_keystore();
  po.initial_peers = options.dds().initial_peers();
  po.ros2 = options.dds().ros2();
  po.security_identity = options.dds().security_identity().empty() ? service : options.dds().security_identity();
  po.name = "mnemo/" + service;
  rt->participant_ = dds::Participant::Create(po, error);
  if (!rt->participant_) return nullptr;
  rt->participant_->Declare(endpoints);
  rt->health_ = dds::HealthPublisher::Create(
      *rt->participant_, service, options.instance(), &rt->counters(),
      std::chrono::milliseconds(static_cast<int64_t>(options.health_period_s() * 1000.0)), error);
  if (!rt->health_) return nullptr;
  rt->context_->SetLastErrorSink([h = rt->health_.get()](const std::string& text) { h->SetLastError(text); });
  if (rt->participant_->ros2()) {
    rt->diagnostics_ = ros2::DiagnosticsMirror::Create(*rt->participant_, &rt->counters(), error);
    if (!rt->diagnostics_) return nullptr;
  }
  if (!options.health_file().empty() || rt->diagnostics_) {
    // One sink, on the health thread: the /diagnostics mirror and the probe file.
    rt->health_->SetSink([d = rt->diagnostics_.get(), file = options.health_file(), r = rt.get()](const msg::Health& h) {
      if (d) d->OnHealth(h);
      if (!file.empty()) r->WriteHealthFile(file, h);
    });
  }
  return rt;
}

void ServiceRuntime::WriteHealthFile(const std::string& path, const msg::Health& h) {
  const std::string tmp = path + ".tmp";
  bool ok = false;
  if (FILE* f = std::fopen(tmp.c_str(), "w")) {
    const char* state = h.state() == msg::SERVICE_RUNNING    ? "SERVICE_RUNNING"
                        : h.state() == msg::SERVICE_DEGRADED ? "SERVICE_DEGRADED"
                        : h.state() == msg::SERVICE_STOPPING ? "SERVICE_STOPPING"
                                                             : "SERVICE_STARTING";
    ok = std::fprintf(f, "%s %lld\n", state, static_cast<long long>(h.stamp().sec())) > 0;
    ok = std::fclose(f) == 0 && ok && std::rename(tmp.c_str(), path.c_str()) == 0;
  }
  if (!ok && !health_file_failed_.exchange(true)) {
    // Once: a probe reading it will say the rest.
    counters().Add("health_file_errors");
    logger_->error("cannot write the health file {}", path);
  }
}

ServiceRuntime::~ServiceRuntime() {
  // Health last-sample first (into the diagnostics too), then the participant (endpoints before the
  // participant).
  health_.reset();
  diagnostics_.reset();
  participant_.reset();
}

void ServiceRuntime::AnnounceReady() {
  health_->SetState(msg::SERVICE_RUNNING);
  logger_->info("ready on domain {}", participant_->domain_id());
  std::printf("mnemo-ready %s domain=%d\n", service_.c_str(), participant_->domain_id());
  std::fflush(stdout);
}


}  // namespace mnemo
