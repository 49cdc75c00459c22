#include "core/quarantine.h"

#include <cstdio>
#include <ctime>

namespace mnemo {

std::string Quarantine(const std::string& path, const std::vector<std::string>& companion_suffixes) {
  const std::string aside = path + ".quarantined." + std::to_string(static_cast<long long>(time(nullptr)));
  if (std::rename(path.c_str(), aside.c_str()) != 0) return "";
  for (const auto& s : companion_suffixes) std::rename((path + s).c_str(), (aside + s).c_str());
  return aside;
}

}  // namespace mnemo
