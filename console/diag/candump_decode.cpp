#include "console/diag/candump_decode.h"

#include <cstdint>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "firmware_iface/candump.h"

namespace pd::diag {
namespace {

// The longest line a candump log can hold (a CAN FD frame with a long interface name and
// candump -x's suffix is under 200 characters): past it, the input is not a log at all (a
// binary file, /dev/zero), and reading on would only grow the line.
constexpr size_t kMaxCandumpLine = 1024;

}  // namespace

int decode_candump_log(std::istream& in, bool json, const FrameDecoder& decode, std::string_view traffic,
                       std::string_view fd_reason) {
  std::string line;
  uint64_t number = 0, bad = 0, fd = 0;
  for (;;) {
    line.clear();
    int c;
    while ((c = in.get()) != EOF && c != '\n' && line.size() <= kMaxCandumpLine) line.push_back(static_cast<char>(c));
    if (c == EOF && line.empty()) break;
    ++number;
    if (line.size() > kMaxCandumpLine) {
      fmt::print(stderr, "pd-diag: line {}: longer than {} characters: the input is not a candump log; stopped\n",
                 number, kMaxCandumpLine);
      return 1;
    }
    if (line.empty()) continue;
    // candump's own notes (DROPCOUNT) and comments go through as they are.
    if (auto note = fw::candump_comment(line)) {
      if (json) fmt::print("{}\n", nlohmann::json{{"comment", std::string(*note)}}.dump());
      else fmt::print("{}\n", *note);
      continue;
    }
    auto l = fw::parse_candump(line);
    if (!l) {
      ++bad;
      fmt::print(stderr, "pd-diag: line {}: {}\n", number, l.error());
      continue;
    }
    const double t = static_cast<double>(l->timestamp_us) * 1e-6;
    if (l->fd) {
      // A valid log line, but not this bus's traffic.
      ++fd;
      const auto& d = *l->fd;
      const std::string id = d.extended ? fmt::format("{:08X}", d.id) : fmt::format("{:03X}", d.id);
      if (json)
        fmt::print(R"({{"time":{:.6f},"interface":"{}","id":"{}","kind":"canfd","len":{},"brs":{},"esi":{},"decoded":false}})"
                   "\n", t, l->interface, id, d.len, (d.flags & fw::kCanFdBrs) != 0, (d.flags & fw::kCanFdEsi) != 0);
      else
        fmt::print("{:.6f} {} {}  CAN FD frame, {} bytes{}{}: not {} ({})\n", t, l->interface, id, d.len,
                   (d.flags & fw::kCanFdBrs) ? ", bit-rate switch" : "", (d.flags & fw::kCanFdEsi) ? ", error passive sender" : "",
                   traffic, fd_reason);
      continue;
    }
    auto m = decode(l->frame);
    if (!m) {
      ++bad;
      fmt::print(stderr, "pd-diag: line {}: {}\n", number, m.error());
      continue;
    }
    if (json) {
      // The line's context first; the frame's id unless the decoder names it itself.
      std::string obj = m->json;
      const bool has_id = obj.find("\"id\":") != std::string::npos;
      obj.insert(1, fmt::format(R"("time":{:.6f},"interface":"{}",)", t, l->interface) +
                        (has_id ? std::string() : fmt::format(R"("id":"{:03X}",)", l->frame.id)));
      fmt::print("{}\n", obj);
    } else {
      fmt::print("{:.6f} {} {:03X}  {}\n", t, l->interface, l->frame.id, m->text);
    }
  }
  if (fd) fmt::print(stderr, "pd-diag: {} CAN FD frames (not {})\n", fd, traffic);
  if (bad) fmt::print(stderr, "pd-diag: {} of {} lines were not {}\n", bad, number, traffic);
  return bad ? 1 : 0;
}

}  // namespace pd::diag
