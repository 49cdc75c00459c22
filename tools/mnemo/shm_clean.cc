// `mnemo shm-clean`: the shared-memory files crashed Fast DDS processes left in /dev/shm.
#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <set>
#include <string>

#include "commands.h"
#include "dds_tools.h"

namespace mnemo::tools {
namespace {

// Which of `wanted` (names in /dev/shm) some process maps, from /proc/*/maps.
bool MappedByAnyone(const std::set<std::string>& wanted, std::set<std::string>* mapped) {
  DIR* d = opendir("/proc");
  if (!d) return false;
  while (dirent* e = readdir(d)) {
    if (!std::isdigit(static_cast<unsigned char>(e->d_name[0]))) continue;
    std::ifstream maps(std::string("/proc/") + e->d_name + "/maps");
    std::string line;
    while (std::getline(maps, line)) {
      const size_t slash = line.find("/dev/shm/");
      if (slash == std::string::npos) continue;
      std::string file = line.substr(slash + 9);
      if (const size_t del = file.find(" (deleted)"); del != std::string::npos) file.resize(del);
      if (wanted.count(file)) mapped->insert(file);
    }
  }
  closedir(d);
  return true;
}

// Fast DDS's files in /dev/shm: data-sharing pools ("fast_datasharing_<writer guid>"), SHM
// transport ports ("fastrtps_port<N>") and segments ("fastrtps_<id>"), their semaphores
// ("sem.fastrtps_...") and lock files ("..._el").
bool IsPool(const std::string& name) { return name.rfind("fast_datasharing_", 0) == 0; }
bool IsPortFile(const std::string& name) {
  return name.rfind("fastrtps_", 0) == 0 || name.rfind("sem.fastrtps_", 0) == 0;
}

// The process that made a data-sharing pool: Fast DDS 2.9 names a pool by its writer's GUID,
// whose prefix holds the low 16 bits of the creator's pid in bytes 4-5, little-endian
// ("fast_datasharing_01.0f.78.fd.43.25.d4.87..." is pid 0x2543's). 0 when the name says nothing.
int PoolPidLow16(const std::string& name) {
  // "fast_datasharing_" (17) + "vv.vv.hh.hh." (12) + "p0.p1"
  if (name.size() < 17 + 12 + 5) return 0;
  const std::string p0 = name.substr(29, 2), p1 = name.substr(32, 2);
  char* end = nullptr;
  const long lo = std::strtol(p0.c_str(), &end, 16);
  if (*end) return 0;
  const long hi = std::strtol(p1.c_str(), &end, 16);
  if (*end) return 0;
  return static_cast<int>(lo | (hi << 8));
}

// The low 16 bits of every live pid: a pool whose maker's bits are here is kept (a reused pid
// keeps a stale pool: conservative).
std::set<int> LivePidsLow16() {
  std::set<int> out;
  if (DIR* d = opendir("/proc")) {
    while (dirent* e = readdir(d)) {
      if (std::isdigit(static_cast<unsigned char>(e->d_name[0]))) out.insert(std::atoi(e->d_name) & 0xffff);
    }
    closedir(d);
  }
  return out;
}

int ShmClean(bool dry_run, bool ports) {
  // 1. Fast DDS's own cleaner: the segments and ports whose lock no process holds.
  int rc = 0;
  if (!dry_run) {
    rc = std::system("fastdds shm clean >/dev/null 2>&1");
    if (rc != 0) std::cerr << "mnemo shm-clean: `fastdds shm clean` failed (is fastdds-tools installed?)\n";
  }
  // 2. What it leaves: the data-sharing pools (a SIGKILLed camera_source leaves 10.8 MB). A pool
  // is stale when the process that made it is gone and no process maps it (readers map a pool
  // for as long as they read from it). Both conditions: a pool being made right now has a live
  // maker, so stacks starting beside this command are safe.
  // 3. With --ports, also SHM port files and semaphores that no process maps. Those names carry
  // no owner: a participant that is creating one this instant may lose it, so only run that
  // when no Fast DDS process is starting on this host.
  std::set<std::string> files;
  if (DIR* d = opendir("/dev/shm")) {
    while (dirent* e = readdir(d)) {
      const std::string name = e->d_name;
      if (IsPool(name) || (ports && IsPortFile(name))) files.insert(name);
    }
    closedir(d);
  }
  std::set<std::string> mapped;
  if (!MappedByAnyone(files, &mapped)) {
    std::cerr << "mnemo shm-clean: cannot read /proc\n";
    return 1;
  }
  const std::set<int> live = LivePidsLow16();
  int removed = 0, kept = 0;
  int64_t freed = 0;
  for (const auto& f : files) {
    const bool lock_file = f.size() > 3 && f.compare(f.size() - 3, 3, "_el") == 0;
    const std::string locked = lock_file ? f.substr(0, f.size() - 3) : "";
    bool in_use = mapped.count(f) || (lock_file && mapped.count(locked));
    if (IsPool(f) && !in_use) {
      const int owner = PoolPidLow16(f);
      in_use = owner == 0 || live.count(owner) > 0;
    }
    if (in_use) {
      ++kept;
      continue;
    }
    const std::string path = "/dev/shm/" + f;
    struct stat st {};
    if (stat(path.c_str(), &st) == 0) freed += st.st_size;
    if (dry_run) {
      std::cout << "stale: " << path << "\n";
      ++removed;
    } else if (unlink(path.c_str()) == 0 || errno == ENOENT) {
      ++removed;
    } else {
      std::cerr << "mnemo shm-clean: cannot remove " << path << ": " << std::strerror(errno) << "\n";
      rc = 1;
    }
  }
  std::cout << (dry_run ? "would remove " : "removed ") << removed << " stale Fast DDS file(s) ("
            << HumanBytes(static_cast<double>(freed)) << "), kept " << kept << " in use\n";
  return rc == 0 ? 0 : 1;
}

}  // namespace

void AddShmCleanCommand(CLI::App& app, int* exit_code) {
  auto dry = std::make_shared<bool>(false);
  auto ports = std::make_shared<bool>(false);
  auto* clean = app.add_subcommand(
      "shm-clean", "remove the shared-memory files crashed Fast DDS processes left in /dev/shm: `fastdds shm clean`, "
                   "then the data-sharing pools it leaves (maker gone, mapped by no process)");
  clean->add_flag("--dry-run", *dry, "list the stale files, remove nothing");
  clean->add_flag("--ports", *ports,
                  "also SHM port files and semaphores no process maps (only when no Fast DDS process is starting on "
                  "this host: their names carry no owner)");
  clean->callback([dry, ports, exit_code] { *exit_code = ShmClean(*dry, *ports); });
}

}  // namespace mnemo::tools
