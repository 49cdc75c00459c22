#include "core/shutdown.h"

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace mnemo {
namespace {

std::mutex g_mutex;
std::condition_variable g_cv;
std::atomic<bool> g_requested{false};

void SignalThread(sigset_t set) {
  int sig = 0;
  while (sigwait(&set, &sig) == 0) {
    RequestShutdown();
    if (sig == SIGINT || sig == SIGTERM) {
      // A second signal while stopping: the user insists. Restore defaults so it kills.
      if (sigwait(&set, &sig) == 0) {
        signal(SIGINT, SIG_DFL);
        signal(SIGTERM, SIG_DFL);
        pthread_sigmask(SIG_UNBLOCK, &set, nullptr);
        raise(sig);
      }
    }
  }
}

}  // namespace

void InstallShutdownHandler() {
  static std::once_flag once;
  std::call_once(once, [] {
    // A closed stdout (the launcher died) must not kill the process mid-write: with SIGPIPE
    // ignored the write fails instead, and the process still shuts down cleanly, removing its
    // shared-memory segments.
    signal(SIGPIPE, SIG_IGN);
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    std::thread(SignalThread, set).detach();
  });
}

bool ShutdownRequested() { return g_requested.load(); }

void RequestShutdown() {
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_requested = true;
  }
  g_cv.notify_all();
}

bool WaitForShutdown(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(g_mutex);
  g_cv.wait_for(lock, timeout, [] { return g_requested.load(); });
  return g_requested.load();
}

void WaitForShutdown() {
  std::unique_lock<std::mutex> lock(g_mutex);
  g_cv.wait(lock, [] { return g_requested.load(); });
}

}  // namespace mnemo
