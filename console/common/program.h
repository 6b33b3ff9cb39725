#pragma once
// What every program's main shares beyond its flags: output that never takes the process
// down, and the last-resort handler that turns an exception nobody caught into one line.
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <expected>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>

#include <fmt/format.h>

namespace pd::console {

// main's last resort: runs `body` and returns its exit status; an exception that escapes it
// (a bug: every failure foreseen has its own message and status) becomes one line,
// "PROGRAM: internal error: WHAT (please report)", and exit status 1, instead of an abort.
int run_main(const char* program, int (*body)(int, char**), int argc, char** argv) noexcept;

// Writes all of `text` to `f`. Never throws (fmt::print does, when the write fails): false,
// and the line counted in unwritten_lines(), when it cannot be written (a full disk under a
// redirected stderr; a pipe whose reader is gone, once ignore_sigpipe() is in effect).
bool write_text(std::FILE* f, std::string_view text) noexcept;
// Lines write_text and say could not write, since the start: for the status and done lines.
uint64_t unwritten_lines() noexcept;

// fmt::print for the processes that drive hardware (the arm, the master, the simulated pucks
// on a real bus): they must not die of their own log. What cannot be written is counted.
template <typename... T>
void say(std::FILE* f, fmt::format_string<T...> format, T&&... args) noexcept {
  std::string text;
  try {
    text = fmt::format(format, std::forward<T>(args)...);
  } catch (...) {   // only the formatting's allocation can throw
    text = "(a log line could not be formatted: out of memory)\n";
  }
  write_text(f, text);
}

// A write to a pipe whose reader has gone (`pd-remote 2>&1 | tee log`, tee killed) would end
// the process with SIGPIPE; ignored, the write fails and is counted instead.
void ignore_sigpipe() noexcept;

// A log file written a line at a time from a loop that must keep its pace (pd-remote's trace,
// every control cycle): the lines gather here and go to the file in large writes, as stdio's
// buffer would, and a write that fails (a full disk, /dev/full) is never fatal: the lines it
// held are counted as lost, the first error is kept, and the loop goes on.
class LineLog {
 public:
  // Creates or truncates `path`; errors name it.
  static std::expected<std::unique_ptr<LineLog>, std::string> open(const std::string& path);
  ~LineLog();
  LineLog(const LineLog&) = delete;
  LineLog& operator=(const LineLog&) = delete;

  // One line, without its '\n'. From one thread at a time.
  void line(std::string_view text);
  // Writes what has gathered, then closes the file (the writing thread, or after it ended).
  // False if any line was lost, now or before.
  bool close();

  // From any thread, for status lines:
  uint64_t lines() const { return lines_.load(); }   // given, since the start
  uint64_t lost() const { return lost_.load(); }     // of those, not in the file
  std::string error() const;                          // the first failure ("" if none)
  const std::string& path() const { return path_; }

 private:
  LineLog(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  void write_out();

  int fd_;
  std::string path_;
  std::string buffer_;
  std::atomic<uint64_t> lines_{0}, lost_{0};
  mutable std::mutex error_mutex_;
  std::string error_;
};

}  // namespace pd::console
