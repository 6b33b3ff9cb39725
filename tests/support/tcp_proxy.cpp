#include "tests/support/tcp_proxy.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <stdexcept>

namespace pd::test {

TcpProxy::TcpProxy(uint16_t target_port) : target_(target_port) {
  listen_on(0);
  thread_ = std::thread([this] { run(); });
}

TcpProxy::~TcpProxy() {
  stop_ = true;
  thread_.join();
  std::lock_guard lock(m_);
  for (auto [a, b] : pairs_) ::close(a), ::close(b);
  if (listener_ >= 0) ::close(listener_);
}

void TcpProxy::listen_on(uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(port);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(fd, 16) != 0)
    throw std::runtime_error("tcp proxy: cannot listen");
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  port_ = ntohs(a.sin_port);
  listener_ = fd;
}

void TcpProxy::cut() {
  std::lock_guard lock(m_);
  for (auto [a, b] : pairs_) {
    // RST rather than FIN: a dropped network, not a polite close.
    linger l{1, 0};
    ::setsockopt(a, SOL_SOCKET, SO_LINGER, &l, sizeof l);
    ::setsockopt(b, SOL_SOCKET, SO_LINGER, &l, sizeof l);
    ::close(a), ::close(b);
  }
  pairs_.clear();
  if (listener_ >= 0) ::close(listener_);
  listener_ = -1;
}

void TcpProxy::restore() {
  std::lock_guard lock(m_);
  if (listener_ < 0) listen_on(port_);
}

void TcpProxy::run() {
  char buf[65536];
  while (!stop_) {
    std::vector<pollfd> fds;
    {
      std::lock_guard lock(m_);
      if (listener_ >= 0) fds.push_back({listener_, POLLIN, 0});
      for (auto [a, b] : pairs_) fds.push_back({a, POLLIN, 0}), fds.push_back({b, POLLIN, 0});
    }
    ::poll(fds.data(), fds.size(), 10);
    std::lock_guard lock(m_);
    for (const auto& p : fds) {
      if (!(p.revents & (POLLIN | POLLHUP | POLLERR))) continue;
      if (p.fd == listener_) {
        const int c = ::accept4(listener_, nullptr, nullptr, SOCK_CLOEXEC);
        if (c < 0) continue;
        const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        a.sin_port = htons(target_);
        if (::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
          ::close(c), ::close(s);
          continue;
        }
        pairs_.emplace_back(c, s);
        continue;
      }
      for (auto it = pairs_.begin(); it != pairs_.end(); ++it) {
        if (it->first != p.fd && it->second != p.fd) continue;
        const int to = it->first == p.fd ? it->second : it->first;
        const ssize_t n = ::read(p.fd, buf, sizeof buf);
        if (n <= 0 || ::write(to, buf, static_cast<size_t>(n)) != n) {
          if (p.fd == it->first)
            last_client_close_ns_ = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::steady_clock::now().time_since_epoch())
                                        .count();
          ::close(it->first), ::close(it->second);
          pairs_.erase(it);
        }
        break;
      }
    }
  }
}

}  // namespace pd::test
