// The stack's processes: started and awaited ready, restarted with a backoff when one dies,
// measured (/proc), and stopped in reverse start order.
#include "stack.h"

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/paths.h"
#include "core/shutdown.h"

namespace mnemo::tools {

using namespace std::chrono_literals;

bool Stack::OwnProcess(const std::string& writer) const {
  if (options_.attach) return true;  // the deployment's services are not the CLI's children
  const auto origin = participant_->OriginOf(writer);
  if (!origin) return false;
  char host[256] = {0};
  gethostname(host, sizeof(host) - 1);
  std::lock_guard<std::mutex> lock(pids_mutex_);
  return origin->host == host && own_pids_.count(origin->pid) > 0;
}

std::unique_ptr<Subprocess> Stack::Launch(const std::string& name, const std::vector<std::string>& args,
                                          std::string* error) {
  Subprocess::Options o;
  o.argv = {paths::ServiceExecutable(name), "--domain", std::to_string(domain_), "--log-level",
            options_.log_level};
  o.argv.insert(o.argv.end(), args.begin(), args.end());
  if (!options_.participant_profile.empty()) {
    o.argv.insert(o.argv.end(), {"--set", "service.dds.participant_profile=" + options_.participant_profile});
  }
  if (options_.statistics) o.argv.insert(o.argv.end(), {"--set", "service.dds.statistics=true"});
  auto config = options_.service_configs.find(name);
  if (config != options_.service_configs.end()) o.argv.insert(o.argv.end(), {"-c", config->second});
  for (const auto& set : options_.service_overrides) {
    if (set.compare(0, name.size() + 1, name + ".") == 0) o.argv.insert(o.argv.end(), {"--set", set.substr(name.size() + 1)});
  }
  o.env = options_.env;
  if (options_.echo_services) o.echo_prefix = "[" + name + "] ";
  auto p = Subprocess::Start(o, error);
  if (!p) {
    *error = name + " did not start: " + *error;
    return nullptr;
  }
  {
    // Before it can speak: its participant is made after the process starts.
    std::lock_guard<std::mutex> lock(pids_mutex_);
    own_pids_.insert(p->pid());
  }
  if (!p->WaitForLine("mnemo-ready", 30s)) {
    // Its own words say why (a bad option, a config error): they belong in our message.
    const auto lines = p->Lines();
    std::string tail;
    for (size_t k = lines.size() > 5 ? lines.size() - 5 : 0; k < lines.size(); ++k) tail += "\n  " + lines[k];
    const auto rc = p->Wait(2s);
    *error = name + " did not become ready" + (rc ? " (exit status " + std::to_string(*rc) + ")" : "") +
             (tail.empty() ? std::string(": it printed nothing") : ":" + tail);
    return nullptr;
  }
  return p;
}

bool Stack::StartService(const std::string& name, std::vector<std::string> args, std::string* error) {
  auto p = Launch(name, args, error);
  if (!p) return false;
  std::lock_guard<std::mutex> lock(services_mutex_);
  services_.push_back({name, std::move(args), std::move(p), 0});
  return true;
}

void Stack::Supervise() {
  // A service that dies is started again with its own arguments after a backoff that doubles per
  // restart (0.5 s to 8 s), and given up after kMaxRestarts: a crash loop must not spin. The
  // episode in flight may fail (its process's state is gone); the run goes on with the next.
  constexpr int kMaxRestarts = 5;
  std::unique_lock<std::mutex> lock(services_mutex_);
  while (!stopping_) {
    supervisor_cv_.wait_for(lock, 250ms, [&] { return stopping_; });
    for (size_t i = 0; i < services_.size() && !stopping_; ++i) {
      auto& svc = services_[i];
      if (!svc.proc) continue;
      const auto rc = svc.proc->Wait(0ms);
      if (!rc) continue;
      if (ShutdownRequested()) break;  // Ctrl-C reached the services too: they are meant to stop
      if (svc.restarts >= kMaxRestarts) {
        std::fprintf(stderr, "mnemo stack: %s exited (status %d) after %d restarts; not restarting it again\n",
                     svc.name.c_str(), *rc, svc.restarts);
        svc.proc.reset();
        continue;
      }
      const auto backoff = std::chrono::milliseconds(500 << std::min(svc.restarts, 4));
      std::fprintf(stderr, "mnemo stack: %s exited (status %d); restarting it in %.1f s (restart %d of at most %d)\n",
                   svc.name.c_str(), *rc, backoff.count() / 1000.0, svc.restarts + 1, kMaxRestarts);
      ++svc.restarts;
      if (supervisor_cv_.wait_for(lock, backoff, [&] { return stopping_; })) break;
      const std::string name = svc.name;
      const std::vector<std::string> args = svc.args;
      lock.unlock();  // a start takes seconds; the run reads services_ meanwhile
      std::string error;
      auto p = Launch(name, args, &error);
      lock.lock();
      if (!p) {
        std::fprintf(stderr, "mnemo stack: restarting %s failed: %s\n", name.c_str(), error.c_str());
        continue;  // tried again on the next pass, with the next backoff
      }
      std::fprintf(stderr, "mnemo stack: restarted %s (pid %d)\n", name.c_str(), static_cast<int>(p->pid()));
      services_[i].proc = std::move(p);
    }
  }
  lock.unlock();
  StopServices();
}

bool Stack::StartDiscoveryServer(std::string* error) {
  const std::string& listen = options_.discovery_server_listen;
  const size_t colon = listen.rfind(':');
  if (colon == std::string::npos) {
    *error = "discovery server address '" + listen + "' is not ip:port";
    return false;
  }
  Subprocess::Options o;
  o.argv = {"/usr/bin/env", "fastdds", "discovery", "-i", "0", "-l", listen.substr(0, colon), "-p", listen.substr(colon + 1)};
  if (options_.echo_services) o.echo_prefix = "[discovery] ";
  discovery_server_ = Subprocess::Start(o, error);
  if (!discovery_server_) return false;
  if (!discovery_server_->WaitForLine("Server Addresses", 30s)) {
    std::string tail;
    for (const auto& l : discovery_server_->Lines()) tail += "\n  " + l;
    *error = "the discovery server on " + listen + " did not start:" + tail;
    return false;
  }
  return true;
}

int Stack::Stop() {
  {
    std::lock_guard<std::mutex> lock(services_mutex_);
    stopping_ = true;
  }
  supervisor_cv_.notify_all();
  assignments_.reset();
  tasks_.reset();
  assignment_reader_.reset();
  actions_.reset();
  // The supervisor stops the services itself (StopServices) before its thread ends: a service it
  // restarted is tied to that thread by PR_SET_PDEATHSIG and would otherwise get a SIGTERM
  // while being stopped.
  if (supervisor_.joinable()) {
    supervisor_.join();
  } else {
    StopServices();
  }
  if (discovery_server_) {
    discovery_server_->Signal(SIGINT);  // fastdds discovery stops on SIGINT
    if (!discovery_server_->Wait(10s)) discovery_server_->Stop();
    discovery_server_.reset();
  }
  if (options_.trainer_assigns && !TrainerStatePath().empty()) {
    for (const char* suffix : {"", "-wal", "-shm"}) unlink((TrainerStatePath() + suffix).c_str());
  }
  return stop_rc_;
}

std::vector<Stack::Usage> Stack::ServiceUsage() {
  std::vector<Usage> out;
  std::lock_guard<std::mutex> lock(services_mutex_);
  const double tick = static_cast<double>(sysconf(_SC_CLK_TCK));
  for (const auto& svc : services_) {
    if (!svc.proc) continue;
    Usage u;
    u.service = svc.name;
    u.pid = static_cast<int>(svc.proc->pid());
    // /proc/PID/stat: fields 14 and 15 are utime and stime in clock ticks; the command name (field
    // 2) is in parentheses and may hold spaces, so count from its closing one.
    std::ifstream stat("/proc/" + std::to_string(u.pid) + "/stat");
    std::string line;
    if (std::getline(stat, line)) {
      std::istringstream rest(line.substr(line.rfind(')') + 2));
      std::string field;
      double utime = 0, stime = 0;
      for (int k = 3; k <= 15 && rest >> field; ++k) {
        if (k == 14) utime = std::atof(field.c_str());
        if (k == 15) stime = std::atof(field.c_str());
      }
      u.cpu_s = (utime + stime) / tick;
    }
    std::ifstream status("/proc/" + std::to_string(u.pid) + "/status");
    while (std::getline(status, line)) {
      if (line.rfind("VmRSS:", 0) == 0) u.rss_mb = std::atof(line.c_str() + 6) / 1024.0;
      if (line.rfind("VmHWM:", 0) == 0) u.peak_rss_mb = std::atof(line.c_str() + 6) / 1024.0;
    }
    out.push_back(u);
  }
  return out;
}

void Stack::StopServices() {
  std::lock_guard<std::mutex> lock(services_mutex_);
  int rc = 0;
  // Reverse start order: the planner stops commanding before the robot goes away.
  for (auto it = services_.rbegin(); it != services_.rend(); ++it) {
    if (it->proc && it->proc->Stop() != 0) rc = 1;
    it->proc.reset();
  }
  services_.clear();
  stop_rc_ = rc;
}

}  // namespace mnemo::tools
