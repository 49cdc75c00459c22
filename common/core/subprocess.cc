#include "core/subprocess.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <cstring>
#include <fstream>

namespace mnemo {

std::unique_ptr<Subprocess> Subprocess::Start(const Options& options, std::string* error) {
  if (options.argv.empty()) {
    if (error) *error = "Subprocess: empty argv";
    return nullptr;
  }
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    if (error) *error = std::string("pipe2: ") + std::strerror(errno);
    return nullptr;
  }
  // The child's stdin is a socket rather than a pipe so that writing to a child that died fails
  // with EPIPE instead of raising SIGPIPE in this process.
  int in[2] = {-1, -1};
  if (options.pipe_stdin && socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, in) != 0) {
    if (error) *error = std::string("socketpair: ") + std::strerror(errno);
    close(fds[0]);
    close(fds[1]);
    return nullptr;
  }
  // Everything the child needs is prepared before fork(): after it only async-signal-safe calls.
  std::vector<char*> argv;
  for (const auto& a : options.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t parent = getpid();

  const pid_t pid = fork();
  if (pid < 0) {
    if (error) *error = std::string("fork: ") + std::strerror(errno);
    close(fds[0]);
    close(fds[1]);
    if (in[0] >= 0) {
      close(in[0]);
      close(in[1]);
    }
    return nullptr;
  }
  if (pid == 0) {
    // Child. The parent may block SIGINT/SIGTERM for its sigwait thread; the child must not
    // inherit that mask or it could never be stopped.
    sigset_t all;
    sigfillset(&all);
    sigprocmask(SIG_UNBLOCK, &all, nullptr);
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);  // the parent died before prctl took effect
    dup2(fds[1], STDOUT_FILENO);
    dup2(fds[1], STDERR_FILENO);
    if (in[1] >= 0) dup2(in[1], STDIN_FILENO);
    for (const auto& [k, v] : options.env) setenv(k.c_str(), v.c_str(), 1);
    execv(argv[0], argv.data());
    const char msg[] = "Subprocess: execv failed\n";
    (void)!write(STDERR_FILENO, msg, sizeof(msg) - 1);
    _exit(127);
  }
  close(fds[1]);
  if (in[1] >= 0) close(in[1]);
  std::unique_ptr<Subprocess> p(new Subprocess());
  p->pid_ = pid;
  p->stdin_fd_ = in[0];
  p->max_lines_ = options.max_lines;
  p->reader_ = std::thread(&Subprocess::ReadLoop, p.get(), fds[0], options.echo_prefix);
  return p;
}

void Subprocess::ReadLoop(int fd, std::string echo_prefix) {
  std::string partial;
  char buf[4096];
  for (;;) {
    const ssize_t n = read(fd, buf, sizeof(buf));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    partial.append(buf, static_cast<size_t>(n));
    size_t pos;
    while ((pos = partial.find('\n')) != std::string::npos) {
      std::string line = partial.substr(0, pos);
      partial.erase(0, pos + 1);
      if (!echo_prefix.empty()) std::fprintf(stderr, "%s%s\n", echo_prefix.c_str(), line.c_str());
      std::lock_guard<std::mutex> lock(mutex_);
      lines_.push_back(std::move(line));
      if (max_lines_ > 0 && lines_.size() > 2 * max_lines_) {
        // Drop in batches: erasing the front of a vector line by line would be quadratic.
        const size_t drop = lines_.size() - max_lines_;
        lines_.erase(lines_.begin(), lines_.begin() + static_cast<std::ptrdiff_t>(drop));
        first_line_ += drop;
      }
      cv_.notify_all();
    }
  }
  close(fd);
  std::lock_guard<std::mutex> lock(mutex_);
  if (!partial.empty()) lines_.push_back(partial);
  output_closed_ = true;
  cv_.notify_all();
}

bool Subprocess::WaitForLine(const std::string& needle, std::chrono::milliseconds timeout,
                             std::string* line) {
  std::unique_lock<std::mutex> lock(mutex_);
  size_t checked = first_line_;  // absolute index: lines dropped by max_lines are not seen again
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    checked = std::max(checked, first_line_);
    for (; checked < first_line_ + lines_.size(); ++checked) {
      if (lines_[checked - first_line_].find(needle) != std::string::npos) {
        if (line) *line = lines_[checked - first_line_];
        return true;
      }
    }
    if (output_closed_) return false;
    if (cv_.wait_until(lock, deadline) == std::cv_status::timeout && checked == first_line_ + lines_.size()) {
      return false;
    }
  }
}

std::vector<std::string> Subprocess::Lines() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lines_;
}

bool Subprocess::NextLine(size_t* cursor, std::string* line, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  const auto ready = [&] { return *cursor < first_line_ + lines_.size() || output_closed_; };
  if (!cv_.wait_for(lock, timeout, ready)) return false;
  if (*cursor < first_line_) *cursor = first_line_;
  if (*cursor >= first_line_ + lines_.size()) return false;  // output ended
  *line = lines_[*cursor - first_line_];
  ++*cursor;
  return true;
}

bool Subprocess::WriteStdin(const void* data, size_t size) {
  if (stdin_fd_ < 0) return false;
  const auto* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = send(stdin_fd_, p, size, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<size_t>(n);
  }
  return true;
}

void Subprocess::CloseStdin() {
  if (stdin_fd_ >= 0) close(stdin_fd_);
  stdin_fd_ = -1;
}

std::optional<int> Subprocess::Wait(std::chrono::milliseconds timeout) {
  if (status_) return status_;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    int wstatus = 0;
    const pid_t r = waitpid(pid_, &wstatus, WNOHANG);
    if (r == pid_) {
      status_ = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : 128 + WTERMSIG(wstatus);
      break;
    }
    if (r < 0 && errno != EINTR) {
      status_ = -1;
      break;
    }
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    // No pidfd/SIGCHLD plumbing: polling an exiting child at 5 ms is cheap and bounded.
    usleep(5000);
  }
  if (reader_.joinable()) reader_.join();
  return status_;
}

void Subprocess::Signal(int sig) {
  if (!status_ && pid_ > 0) kill(pid_, sig);
}

int Subprocess::Stop(std::chrono::milliseconds grace) {
  if (status_) return *status_;
  Signal(SIGTERM);
  if (auto s = Wait(grace)) return *s;
  Signal(SIGKILL);
  auto s = Wait(std::chrono::seconds(5));
  return s ? *s : -1;
}

Subprocess::~Subprocess() {
  CloseStdin();
  Stop();
  if (reader_.joinable()) reader_.join();
}

std::vector<pid_t> ChildrenOf(pid_t parent) {
  std::vector<pid_t> out;
  DIR* d = opendir("/proc");
  if (!d) return out;
  while (dirent* e = readdir(d)) {
    const pid_t pid = static_cast<pid_t>(std::atoi(e->d_name));
    if (pid <= 0) continue;
    std::ifstream status("/proc/" + std::string(e->d_name) + "/status");
    std::string line;
    while (std::getline(status, line)) {
      if (line.rfind("PPid:", 0) == 0) {
        if (std::atoi(line.c_str() + 5) == parent) out.push_back(pid);
        break;
      }
    }
  }
  closedir(d);
  return out;
}

pid_t ChildNamed(pid_t parent, const std::string& name) {
  for (pid_t c : ChildrenOf(parent)) {
    std::ifstream cmdline("/proc/" + std::to_string(c) + "/cmdline");
    std::string argv0;
    std::getline(cmdline, argv0, '\0');
    if (argv0.size() > name.size() && argv0.compare(argv0.size() - name.size() - 1, std::string::npos, "/" + name) == 0) {
      return c;
    }
  }
  return 0;
}

}  // namespace mnemo
