#pragma once
// Starts a real process, reads its merged stdout+stderr line by line, waits for a readiness
// line, and stops it. Used by system tests, by benchmarks that need a second process, and by
// services that talk to a helper process over its stdin and stdout (the detector's model runner).
//
// The child gets PR_SET_PDEATHSIG(SIGTERM): when the process that started it dies, even by
// SIGKILL, the child is told to stop, so a killed test leaves no process behind. The signal is
// tied to the *thread* that called Start(): start children from a thread that outlives them.
#include <sys/types.h>

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace mnemo {

class Subprocess {
 public:
  struct Options {
    std::vector<std::string> argv;                            ///< argv[0] is the executable path
    std::vector<std::pair<std::string, std::string>> env;     ///< added to the inherited environment
    std::string echo_prefix;  ///< when set, each output line is also written to stderr with it
    /// Give the child a stdin to write to (WriteStdin); otherwise it inherits ours.
    bool pipe_stdin = false;
    /// Keep at most this many output lines (the oldest go); 0: all. A long-lived child that
    /// answers every request with a line would otherwise grow them without bound.
    size_t max_lines = 0;
  };

  /// Forks and execs; nullptr and `error` filled when the process could not start.
  static std::unique_ptr<Subprocess> Start(const Options& options, std::string* error);

  /// Stops the child (SIGTERM, then SIGKILL after 5 s) if it still runs.
  ~Subprocess();

  Subprocess(const Subprocess&) = delete;
  Subprocess& operator=(const Subprocess&) = delete;

  /// Waits until a line containing `needle` was printed (true), the process exited or the timeout
  /// passed (false). Lines printed before the call count. The matching line goes to `line`.
  bool WaitForLine(const std::string& needle, std::chrono::milliseconds timeout,
                   std::string* line = nullptr);

  /// Every line printed so far (the last max_lines).
  std::vector<std::string> Lines() const;

  /// The line with index `*cursor` (0 = the first line the child printed), waiting up to
  /// `timeout`; advances `*cursor`. False on timeout, or when the child's output ended first. A
  /// cursor behind lines dropped by max_lines skips to the oldest kept.
  bool NextLine(size_t* cursor, std::string* line, std::chrono::milliseconds timeout);

  /// Writes all of `data` to the child's stdin (Options::pipe_stdin); false once the child closed
  /// it or exited (never SIGPIPE).
  bool WriteStdin(const void* data, size_t size);
  /// Closes the child's stdin: it reads end of file.
  void CloseStdin();

  /// Waits for the process to exit; its exit status (128+signal when killed by a signal), or
  /// nullopt on timeout.
  std::optional<int> Wait(std::chrono::milliseconds timeout);

  /// SIGTERM, then SIGKILL after `grace`; returns the exit status.
  int Stop(std::chrono::milliseconds grace = std::chrono::seconds(5));

  /// Sends `signal` to the child without waiting.
  void Signal(int signal);

  pid_t pid() const { return pid_; }

 private:
  Subprocess() = default;
  void ReadLoop(int fd, std::string echo_prefix);

  pid_t pid_ = -1;
  int stdin_fd_ = -1;  // our end of the child's stdin (a socket: send() with MSG_NOSIGNAL)
  size_t max_lines_ = 0;
  std::thread reader_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<std::string> lines_;
  size_t first_line_ = 0;  // index of lines_[0] among every line printed
  bool output_closed_ = false;
  std::optional<int> status_;
};

/// The running children of `parent` (from /proc; Linux).
std::vector<pid_t> ChildrenOf(pid_t parent);
/// The child of `parent` running the binary `name` (its argv[0] ends in "/name"), or 0.
pid_t ChildNamed(pid_t parent, const std::string& name);

}  // namespace mnemo
