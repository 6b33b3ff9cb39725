#include "console/common/program.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <exception>
#include <system_error>

namespace pd::console {
namespace {

std::atomic<uint64_t> g_unwritten{0};
std::atomic<int> g_stdout_errno{0};   // the first failed write_text to stdout

// At 500 trace lines a second, a write every quarter second or so, as often as stdio's buffer
// would write them.
constexpr size_t kLineLogBuffer = 8 * 1024;

}  // namespace

int run_main(const char* program, int (*body)(int, char**), int argc, char** argv) noexcept {
  // No allocation on this path: the exception may be bad_alloc.
  char line[1024];
  try {
    const int status = body(argc, argv);
    // What the program printed must have reached its standard output (a full disk, a closed
    // pipe): otherwise it did not do its job, as coreutils' close_stdout says.
    const bool flushed = std::fflush(stdout) == 0 && !std::ferror(stdout);
    if (!flushed || g_stdout_errno.load() != 0) {
      const int err = !flushed ? (errno ? errno : EIO) : g_stdout_errno.load();
      std::snprintf(line, sizeof line, "%s: writing the output: %s\n", program, std::strerror(err));
      write_text(stderr, line);
      return status == 0 ? 1 : status;
    }
    return status;
  } catch (const std::system_error& e) {
    // fmt::print throws this when a write fails: the output's fault, not the program's.
    if (std::strstr(e.what(), "cannot write to file") != nullptr)
      std::snprintf(line, sizeof line, "%s: writing the output: %s\n", program, e.code().message().c_str());
    else
      std::snprintf(line, sizeof line, "%s: internal error: %s (please report)\n", program, e.what());
  } catch (const std::exception& e) {
    std::snprintf(line, sizeof line, "%s: internal error: %s (please report)\n", program, e.what());
  } catch (...) {
    std::snprintf(line, sizeof line, "%s: internal error: an exception that is not a std::exception (please report)\n",
                  program);
  }
  write_text(stderr, line);
  return 1;
}

bool write_text(std::FILE* f, std::string_view text) noexcept {
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size() && std::fflush(f) == 0;
  if (!ok) {
    int expected = 0;
    if (f == stdout) g_stdout_errno.compare_exchange_strong(expected, errno ? errno : EIO);
    g_unwritten.fetch_add(std::max<uint64_t>(1, std::count(text.begin(), text.end(), '\n')));
    std::clearerr(f);   // the next line may get through (the disk has room again)
  }
  return ok;
}

uint64_t unwritten_lines() noexcept { return g_unwritten.load(); }

void ignore_sigpipe() noexcept { std::signal(SIGPIPE, SIG_IGN); }

std::expected<std::unique_ptr<LineLog>, std::string> LineLog::open(const std::string& path) {
  // Never waits: not to open a pipe before its reader has (ENXIO instead of blocking), nor on
  // a write the reader is not keeping up with (EAGAIN: those lines are counted lost). O_NONBLOCK
  // changes nothing for a regular file.
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NONBLOCK, 0644);
  if (fd < 0 && errno == ENXIO)
    return std::unexpected(fmt::format("{}: a pipe with no reader: start its reader first (a log never waits for one)", path));
  if (fd < 0) return std::unexpected(fmt::format("{}: cannot open for writing: {}", path, std::strerror(errno)));
  return std::unique_ptr<LineLog>(new LineLog(fd, path));
}

LineLog::~LineLog() { close(); }

void LineLog::line(std::string_view text) {
  if (fd_ < 0) {
    ++lines_;
    ++lost_;
    return;
  }
  buffer_.append(text);
  buffer_.push_back('\n');
  ++lines_;
  if (buffer_.size() >= kLineLogBuffer) write_out();
}

void LineLog::write_out() {
  size_t done = 0;
  while (done < buffer_.size()) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)
                                  ? "a pipe whose reader is not keeping up (lines dropped, never waited for)"
                              : n < 0 ? std::strerror(errno)
                                      : "the write took nothing";
      // The line cut short counts as lost with those after it: it is not whole in the file.
      const auto rest = std::string_view(buffer_).substr(done);
      lost_ += static_cast<uint64_t>(std::count(rest.begin(), rest.end(), '\n'));
      std::lock_guard lock(error_mutex_);
      if (error_.empty()) error_ = why;
      break;
    }
    done += static_cast<size_t>(n);
  }
  buffer_.clear();
}

bool LineLog::close() {
  if (fd_ >= 0) {
    write_out();
    if (::close(fd_) != 0) {   // a network file system reports a failed write only here
      std::lock_guard lock(error_mutex_);
      if (error_.empty()) error_ = fmt::format("closing it: {}", std::strerror(errno));
    }
    fd_ = -1;
  }
  return lost_ == 0 && error().empty();
}

std::string LineLog::error() const {
  std::lock_guard lock(error_mutex_);
  return error_;
}

}  // namespace pd::console
