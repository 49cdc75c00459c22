#pragma once
#include <string>
#include <string_view>

namespace mnemo {
/// `s` without leading and trailing whitespace (std::isspace).
std::string Trim(std::string_view s);
/// "CounterTop" -> "counter_top", "TVStand" -> "tv_stand".
std::string SnakeCase(const std::string& type);
}  // namespace mnemo
