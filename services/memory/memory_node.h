#pragma once
// The memory service's DDS edge. Multi-tenant by robot_id: each robot has its own M^t and
// proposer. Subscribes frames, robot state, static map, actions and action results; publishes
// each frame's ops (mnemo/memory/updates) and the entity list (mnemo/memory/state, transient
// local, keyed by robot). A new episode resets the robot's memory to M^0; state is saved to disk
// and restored on start.
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "dds/endpoint.h"
#include "geometric_proposer.h"
#include "memory.h"
#include "mnemo/config/memory.pb.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "service/service_runtime.h"

namespace mnemo::memory {

bool ValidateConfig(const config::MemoryConfig& c, const ConfigLoader& loader, ConfigError* error);

class MemoryNode {
 public:
  static std::unique_ptr<MemoryNode> Create(const config::MemoryConfig& config, ServiceRuntime& runtime, std::string* error);
  ~MemoryNode();
  int Run();

 private:
  struct Tenant {
    Memory memory;
    std::unique_ptr<GeometricProposer> proposer;
    std::string episode;
    bool have_map = false;
    uint64_t frame_seq = 0;
    int frames_since_save = 0;
    std::map<std::string, msg::Action> actions;  // by action_id, until their result
  };
  MemoryNode(const config::MemoryConfig& config, ServiceRuntime& runtime) : config_(config), rt_(runtime) {}
  bool Init(std::string* error);
  Tenant& TenantFor(const std::string& robot);
  void OnStaticMap(const msg::StaticMap& m);
  void OnFrame(const msg::Frame& f);
  void OnRobotState(const msg::RobotState& s);
  void OnAction(const msg::Action& a);
  void OnResult(const msg::ActionResult& r);
  void Publish(const std::string& robot, Tenant& t, const std::vector<Op>& ops, const std::string& text);
  void Save(const std::string& robot, Tenant& t);
  void Reject(const std::string& what, const std::string& why);
  std::string StatePath(const std::string& robot) const;

  config::MemoryConfig config_;
  ServiceRuntime& rt_;
  std::mutex mutex_;  // tenants; callbacks of different readers may run concurrently
  std::map<std::string, Tenant> tenants_;
  std::unique_ptr<dds::Writer<msg::MemoryUpdatePubSubType>> updates_;
  std::unique_ptr<dds::Writer<msg::MemoryStatePubSubType>> state_;
  std::unique_ptr<dds::Reader<msg::StaticMapPubSubType>> maps_;
  std::unique_ptr<dds::Reader<msg::FramePubSubType>> frames_;
  std::unique_ptr<dds::Reader<msg::RobotStatePubSubType>> robot_states_;
  std::unique_ptr<dds::Reader<msg::ActionPubSubType>> actions_;
  std::unique_ptr<dds::Reader<msg::ActionResultPubSubType>> results_;
};

}  // namespace mnemo::memory
