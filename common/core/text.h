#pragma once
#include <string>

namespace mnemo {
/// "CounterTop" -> "counter_top", "TVStand" -> "tv_stand".
std::string SnakeCase(const std::string& type);
}  // namespace mnemo
