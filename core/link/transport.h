#pragma once
// One site's end of the link: envelopes out, envelopes in. The simulated link implements it
// now; a network transport replaces it without touching the sites.
#include <vector>

#include "core/link/messages.pb.h"

namespace pd::link {

class Transport {
 public:
  virtual ~Transport() = default;
  virtual void send(msg::Envelope envelope) = 0;
  // Everything that has arrived since the last call, oldest first.
  virtual std::vector<msg::Envelope> receive() = 0;
};

}  // namespace pd::link
