#pragma once
// The robots a multi-tenant service (memory, planner) serves: its config's `robots`, a
// comma-separated list of robot ids; empty serves every robot.
#include <set>
#include <string>

namespace mnemo {

class RobotSet {
 public:
  /// False with `error` when an entry is empty (",," or a trailing comma) or has spaces inside.
  bool Parse(const std::string& list, std::string* error) {
    ids_.clear();
    if (list.empty()) return true;
    size_t start = 0;
    while (true) {
      const size_t end = list.find(',', start);
      std::string id = list.substr(start, end == std::string::npos ? std::string::npos : end - start);
      id.erase(0, id.find_first_not_of(' '));
      id.erase(id.find_last_not_of(' ') + 1);
      if (id.empty() || id.find(' ') != std::string::npos) {
        *error = "'" + list + "' must be robot ids separated by commas";
        return false;
      }
      ids_.insert(id);
      if (end == std::string::npos) return true;
      start = end + 1;
    }
  }
  bool Serves(const std::string& robot) const { return ids_.empty() || ids_.count(robot) > 0; }
  bool all() const { return ids_.empty(); }

 private:
  std::set<std::string> ids_;
};

}  // namespace mnemo
