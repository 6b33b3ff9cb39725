#pragma once
// A site's end of the simulated link with a switch: the other site's connection there or gone,
// as a network link would report it.
#include "core/link/transport.h"

namespace pd::test {

class SwitchedTransport final : public link::Transport {
 public:
  explicit SwitchedTransport(link::Transport& inner) : inner_(inner) {}
  void send(link::msg::Envelope e) override { inner_.send(std::move(e)); }
  std::vector<link::msg::Envelope> receive() override { return inner_.receive(); }
  bool peer_present() const override { return present; }
  uint64_t link_epoch() const override { return epoch; }
  bool present = true;
  uint64_t epoch = 1;   // a network link counts each time it comes up

 private:
  link::Transport& inner_;
};

}  // namespace pd::test
