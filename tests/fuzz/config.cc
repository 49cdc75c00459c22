// The config loader (protobuf text format plus --set overrides) on the real service configs: no
// input crashes it, and every rejection names what is wrong.
#include <memory>
#include <string>
#include <vector>

#include "core/config.h"
#include "fuzz_entry.h"
#include "mnemo/config/camera_source.pb.h"
#include "mnemo/config/memory.pb.h"
#include "mnemo/config/planner.pb.h"

MNEMO_FUZZ_TARGET(config) {
  if (size == 0) return 0;
  // First byte: which service's config. Then NUL-separated parts: the file, then overrides.
  std::unique_ptr<google::protobuf::Message> config;
  switch (data[0] % 3) {
    case 0: config = std::make_unique<mnemo::config::MemoryConfig>(); break;
    case 1: config = std::make_unique<mnemo::config::CameraSourceConfig>(); break;
    default: config = std::make_unique<mnemo::config::PlannerConfig>(); break;
  }
  const std::string in(reinterpret_cast<const char*>(data + 1), size - 1);
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const size_t end = in.find('\0', start);
    parts.push_back(in.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  const std::string path = std::string(mnemo::fuzz::ScratchDir()) + "/config.pbtxt";
  mnemo::fuzz::WriteFile(path.c_str(), reinterpret_cast<const uint8_t*>(parts[0].data()), parts[0].size());
  const std::vector<std::string> overrides(parts.begin() + 1, parts.end());
  mnemo::ConfigLoader loader;
  mnemo::ConfigError error;
  if (!loader.Load(path, overrides, config.get(), &error)) {
    MNEMO_FUZZ_CHECK(!error.message.empty());
    MNEMO_FUZZ_CHECK(!error.ToString().empty());
    return 0;
  }
  // What loaded is a complete message that serialises (required fields, if any, are set).
  MNEMO_FUZZ_CHECK(config->IsInitialized());
  std::string bytes;
  MNEMO_FUZZ_CHECK(config->SerializeToString(&bytes));
  return 0;
}
