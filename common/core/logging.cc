#include "core/logging.h"

#include <spdlog/sinks/stdout_color_sinks.h>

namespace mnemo {

bool ParseLogLevel(const std::string& level, spdlog::level::level_enum* out) {
  const auto parsed = spdlog::level::from_str(level);
  // from_str maps unknown names to "off"; only accept "off" when it was asked for.
  if (parsed == spdlog::level::off && level != "off") return false;
  *out = parsed;
  return true;
}

std::shared_ptr<spdlog::logger> MakeLogger(const std::string& name, const std::string& level,
                                           std::string* error) {
  spdlog::level::level_enum lvl;
  if (!ParseLogLevel(level, &lvl)) {
    if (error) *error = "unknown log level '" + level + "' (trace|debug|info|warn|error|critical|off)";
    return nullptr;
  }
  auto logger = spdlog::get(name);
  if (!logger) logger = spdlog::stderr_color_mt(name);
  logger->set_level(lvl);
  logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ [%n] %v");
  return logger;
}

}  // namespace mnemo
