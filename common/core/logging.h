#pragma once
// One named spdlog logger per service (STYLE 8). Lines go to stderr so that stdout stays free for
// machine-readable output (readiness lines, benchmark JSON).
#include <memory>
#include <string>

#include <spdlog/spdlog.h>

namespace mnemo {

/// Creates (or returns) the logger `name`, logging to stderr at `level` ("info", "debug", ...).
/// Returns nullptr and fills `error` when `level` is not a spdlog level name.
std::shared_ptr<spdlog::logger> MakeLogger(const std::string& name, const std::string& level,
                                           std::string* error);

/// Parses a level name; false when unknown.
bool ParseLogLevel(const std::string& level, spdlog::level::level_enum* out);

}  // namespace mnemo
