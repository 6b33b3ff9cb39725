#pragma once
// A TCP forwarder on loopback that a test can cut and restore: the network between the two
// sites dropping (connections reset, new ones refused) and coming back, without a kernel
// that has netem.
#include <atomic>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

namespace pd::test {

class TcpProxy {
 public:
  // Forwards 127.0.0.1:port() to 127.0.0.1:target_port.
  explicit TcpProxy(uint16_t target_port);
  ~TcpProxy();
  uint16_t port() const { return port_; }
  // Resets every connection and refuses new ones until restore().
  void cut();
  void restore();
  // When a client's connection last closed (steady clock, ns; 0: never): the moment the
  // other end is told, since the proxy passes the close on at once.
  int64_t last_client_close_ns() const { return last_client_close_ns_; }

 private:
  void run();
  void listen_on(uint16_t port);
  uint16_t target_;
  uint16_t port_ = 0;
  std::mutex m_;
  int listener_ = -1;
  std::vector<std::pair<int, int>> pairs_;   // client fd, server fd
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> last_client_close_ns_{0};
  std::thread thread_;
};

}  // namespace pd::test
