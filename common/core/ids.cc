#include "core/ids.h"

#include <cctype>

#include "core/rate_limited_log.h"

namespace mnemo {
namespace {

bool Check(const std::string& id, const std::string& extra, std::string* why) {
  if (id.empty()) {
    *why = "is empty";
    return false;
  }
  if (id.size() > kMaxIdLength) {
    *why = "is " + std::to_string(id.size()) + " characters (at most " + std::to_string(kMaxIdLength) + ")";
    return false;
  }
  for (unsigned char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                    c == '-' || extra.find(static_cast<char>(c)) != std::string::npos;
    if (!ok) {
      *why = "'" + RateLimitedLog::Cut(id, 40) + "' has a character outside [A-Za-z0-9_-" + extra + "]";
      return false;
    }
  }
  if (id[0] == '/' || id[0] == '.' || id.find("..") != std::string::npos) {
    *why = "'" + id + "' starts with '/' or '.' or holds '..'";
    return false;
  }
  return true;
}

}  // namespace

bool ValidId(const std::string& id, std::string* why) { return Check(id, ".:/", why); }
bool ValidRobotId(const std::string& id, std::string* why) { return Check(id, "", why); }

bool EntityIdOfName(const std::string& name, uint32_t* id) {
  const size_t us = name.rfind('_');
  if (us == std::string::npos || us + 1 >= name.size() || name.size() - us - 1 > 9) return false;
  uint32_t v = 0;
  for (size_t i = us + 1; i < name.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(name[i]))) return false;
    v = v * 10 + static_cast<uint32_t>(name[i] - '0');
  }
  *id = v;
  return true;
}

}  // namespace mnemo
