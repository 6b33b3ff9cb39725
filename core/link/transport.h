#pragma once
// One site's end of the link: envelopes out, envelopes in. The simulated link (pd-sim) and
// the network link (pd-remote, pd-console) implement it; the sites do not know which.
#include <cstdint>
#include <optional>
#include <vector>

#include "core/link/messages.pb.h"

namespace pd::link {

class Transport {
 public:
  virtual ~Transport() = default;
  virtual void send(msg::Envelope envelope) = 0;
  // Everything that has arrived since the last call, oldest first.
  virtual std::vector<msg::Envelope> receive() = 0;
  // Whether the other site is connected now. The simulated link always is.
  virtual bool peer_present() const { return true; }
  // A reading of the other site's clock in this site's clock, once the offset is known. The
  // simulated sites share one clock.
  virtual std::optional<int64_t> peer_to_local_ns(int64_t peer_ns) const { return peer_ns; }
  // Counts the times the link came up: whatever a site learnt from its peer before the
  // last change (where the arm was) is stale. The simulated link comes up once.
  virtual uint64_t link_epoch() const { return 1; }
};

}  // namespace pd::link
