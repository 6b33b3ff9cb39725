#include "firmware_iface/candump.h"

#include <algorithm>
#include <charconv>
#include <vector>

#include <fmt/format.h>

namespace pd::fw {
namespace {

std::expected<uint64_t, std::string> hex(std::string_view s, std::string_view what) {
  uint64_t v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v, 16);
  if (ec != std::errc() || p != s.data() + s.size() || s.empty())
    return std::unexpected(fmt::format("{} '{}' is not hexadecimal", what, s));
  return v;
}

}  // namespace

std::string format_candump(const CandumpLine& line) {
  const auto& f = line.frame;
  const int64_t sec = line.timestamp_us / 1000000;
  const int64_t usec = line.timestamp_us % 1000000;
  std::string out = fmt::format("({}.{:06}) {} ", sec, usec, line.interface);
  if (line.fd) {
    const CanFdFrame& d = *line.fd;
    out += d.extended ? fmt::format("{:08X}##", d.id) : fmt::format("{:03X}##", d.id);
    out += fmt::format("{:X}", d.flags & 0xF);
    for (int i = 0; i < d.len; ++i) out += fmt::format("{:02X}", d.data[i]);
  } else if (f.extended || f.error)
    out += fmt::format("{:08X}#", f.id | (f.error ? kCanErrFlag : 0u));
  else
    out += fmt::format("{:03X}#", f.id);
  if (line.fd) {
  } else if (f.remote) {
    out += f.len ? fmt::format("R{}", f.len) : std::string("R");
  } else {
    for (int i = 0; i < f.len; ++i) out += fmt::format("{:02X}", f.data[i]);
  }
  if (line.direction == CandumpDirection::Rx) out += " R";
  if (line.direction == CandumpDirection::Tx) out += " T";
  return out;
}

std::expected<CandumpLine, std::string> parse_candump(std::string_view s) {
  auto fail = [&](std::string why) {
    return std::unexpected(fmt::format("candump line '{}': {}", s, why));
  };
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.remove_suffix(1);
  if (s.size() < 2 || s[0] != '(') return fail("must start with '(timestamp)'");
  const auto close = s.find(')');
  if (close == std::string_view::npos) return fail("no ')' after the timestamp");
  const auto stamp = s.substr(1, close - 1);
  const auto dot = stamp.find('.');
  if (dot == std::string_view::npos || stamp.size() - dot - 1 != 6) return fail("timestamp must be SEC.USEC with 6 digits");
  if (dot == 0 || dot > 12 ||
      !std::all_of(stamp.begin(), stamp.end(), [](char ch) { return ch == '.' || (ch >= '0' && ch <= '9'); }))
    return fail("timestamp must be SEC.USEC, digits only");
  int64_t sec = 0, usec = 0;
  {
    auto a = std::from_chars(stamp.data(), stamp.data() + dot, sec);
    auto b = std::from_chars(stamp.data() + dot + 1, stamp.data() + stamp.size(), usec);
    if (a.ec != std::errc() || a.ptr != stamp.data() + dot || b.ec != std::errc() ||
        b.ptr != stamp.data() + stamp.size() || sec < 0)
      return fail("timestamp is not a number");
  }
  auto rest = s.substr(close + 1);
  if (rest.empty() || rest[0] != ' ') return fail("expected ' ' after the timestamp");
  rest.remove_prefix(1);
  // candump right-aligns the interface names of a multi-interface dump ("(...)  can0 ...").
  while (!rest.empty() && rest[0] == ' ') rest.remove_prefix(1);
  const auto space = rest.find(' ');
  if (space == 0 || space == std::string_view::npos) return fail("expected 'INTERFACE ID#DATA'");
  CandumpLine out;
  out.timestamp_us = sec * 1000000 + usec;
  out.interface = std::string(rest.substr(0, space));
  auto frame = rest.substr(space + 1);
  // candump -x appends the direction: " R" (received) or " T" (sent by this host).
  if (const auto dir = frame.find(' '); dir != std::string_view::npos) {
    const auto d = frame.substr(dir + 1);
    if (d == "R") out.direction = CandumpDirection::Rx;
    else if (d == "T") out.direction = CandumpDirection::Tx;
    else return fail(fmt::format("after the frame, expected ' R' or ' T', got '{}'", d));
    frame = frame.substr(0, dir);
  }
  const auto hash = frame.find('#');
  if (hash == std::string_view::npos) return fail("no '#' between id and data");
  const auto id_text = frame.substr(0, hash);
  auto data_text = frame.substr(hash + 1);
  auto id = hex(id_text, "id");
  if (!id) return fail(id.error());
  if (!data_text.empty() && data_text[0] == '#') {   // CAN FD: ##<flags><data>
    if (*id & kCanErrFlag && id_text.size() == 8) return fail("a CAN FD frame cannot be an error frame");
    CanFdFrame d;
    if (id_text.size() == 3) {
      if (*id > 0x7FF) return fail("standard id above 0x7FF");
    } else if (id_text.size() == 8) {
      if (*id > 0x1FFFFFFF) return fail("extended id above 0x1FFFFFFF");
      d.extended = true;
    } else {
      return fail("id must have 3 (standard) or 8 (extended) hex digits");
    }
    d.id = static_cast<uint32_t>(*id);
    data_text.remove_prefix(1);
    if (data_text.empty()) return fail("CAN FD frame: no flags digit after '##'");
    auto flags = hex(data_text.substr(0, 1), "CAN FD flags");
    if (!flags) return fail(flags.error());
    d.flags = static_cast<uint8_t>(*flags);
    data_text.remove_prefix(1);
    if (data_text.size() % 2 != 0) return fail("data has an odd number of hex digits");
    if (data_text.size() > 2u * kCanFdMaxLen) return fail("more than 64 data bytes");
    d.len = static_cast<uint8_t>(data_text.size() / 2);
    for (int i = 0; i < d.len; ++i) {
      auto b = hex(data_text.substr(2 * i, 2), "data byte");
      if (!b) return fail(b.error());
      d.data[i] = static_cast<uint8_t>(*b);
    }
    out.fd = d;
    return out;
  }
  CanFrame& f = out.frame;
  if (id_text.size() == 3) {
    if (*id > 0x7FF) return fail("standard id above 0x7FF");
    f.id = static_cast<uint32_t>(*id);
  } else if (id_text.size() == 8) {
    if (*id & kCanErrFlag) {
      f.error = true;
      f.id = static_cast<uint32_t>(*id & ~kCanErrFlag) & 0x1FFFFFFF;
    } else {
      if (*id > 0x1FFFFFFF) return fail("extended id above 0x1FFFFFFF");
      f.extended = true;
      f.id = static_cast<uint32_t>(*id);
    }
  } else {
    return fail("id must have 3 (standard) or 8 (extended) hex digits");
  }
  if (data_text.size() >= 1 && data_text[0] == 'R') {
    f.remote = true;
    data_text.remove_prefix(1);
    if (!data_text.empty()) {
      auto dlc = hex(data_text, "remote length");
      if (!dlc || *dlc > 8) return fail("remote frame length must be one digit 0-8");
      f.len = static_cast<uint8_t>(*dlc);
    }
    return out;
  }
  if (data_text.size() % 2 != 0) return fail("data has an odd number of hex digits");
  if (data_text.size() > 16) return fail("more than 8 data bytes");
  f.len = static_cast<uint8_t>(data_text.size() / 2);
  for (int i = 0; i < f.len; ++i) {
    auto b = hex(data_text.substr(2 * i, 2), "data byte");
    if (!b) return fail(b.error());
    f.data[i] = static_cast<uint8_t>(*b);
  }
  return out;
}

std::optional<std::string_view> candump_comment(std::string_view line) {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  if (line.starts_with("DROPCOUNT:") || line.starts_with("#")) return line;
  return std::nullopt;
}

std::string format_dropcount(std::string_view interface, uint32_t dropped, uint32_t total) {
  return fmt::format("DROPCOUNT: dropped {} CAN frame{} on '{}' socket (total drops {})", dropped,
                     dropped > 1 ? "s" : "", interface, total);
}

namespace {

bool is_hex_digit(char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F'); }

// cansend's data: hex pairs, each optionally after one '.'; at most `max` bytes. cansend reads
// `max` bytes and ignores whatever follows; here what follows is refused (but a last '.').
std::expected<std::vector<uint8_t>, std::string> cansend_data(std::string_view s, size_t max, std::string_view kind) {
  std::vector<uint8_t> out;
  size_t i = 0;
  while (i < s.size()) {
    if (s[i] == '.') ++i;
    if (i >= s.size()) break;
    if (out.size() == max)
      return std::unexpected(fmt::format("more than {} data bytes in a {} frame (cansend would send the first {} "
                                         "and drop '{}')",
                                         max, kind, max, s.substr(i)));
    if (!is_hex_digit(s[i]) || i + 1 >= s.size() || !is_hex_digit(s[i + 1])) {
      if (i + 1 >= s.size() && is_hex_digit(s[i]))
        return std::unexpected(std::string("data has an odd number of hex digits (bytes are two digits each)"));
      return std::unexpected(fmt::format("'{}' at data position {}: data bytes are two hex digits, optionally "
                                         "separated by '.'", s.substr(i, 2), i));
    }
    out.push_back(static_cast<uint8_t>(*hex(s.substr(i, 2), "data byte")));
    i += 2;
  }
  return out;
}

}  // namespace

std::expected<std::variant<CanFrame, CanFdFrame>, std::string> parse_cansend(std::string_view s) {
  auto fail = [&](std::string why) { return std::unexpected(fmt::format("'{}': {}", s, why)); };
  const auto hash = s.find('#');
  if (hash == std::string_view::npos) return fail("expected ID#DATA, ID#R[LEN] or ID##FLAGS[DATA], as cansend takes it (e.g. 001#05)");
  if (hash != 3 && hash != 8)
    return fail(fmt::format("the id has {} characters; it must have 3 hex digits (standard) or 8 (extended)", hash));
  const auto id_text = s.substr(0, hash);
  if (!std::all_of(id_text.begin(), id_text.end(), is_hex_digit))
    return fail(fmt::format("id '{}' is not hexadecimal", id_text));
  const uint32_t id = static_cast<uint32_t>(*hex(id_text, "id"));
  const bool extended = hash == 8;
  if (!extended && id > 0x7FF)
    return fail(fmt::format("standard id 0x{:03X} does not fit 11 bits (cansend sends it anyway, and receivers "
                            "read 0x{:03X})", id, id & 0x7FF));
  if (extended && (id & kCanErrFlag))
    return fail(fmt::format("id 0x{:08X} has the error-frame flag 0x20000000: error frames come from the CAN "
                            "controller, not from a program", id));
  if (extended && id > 0x1FFFFFFF)
    return fail(fmt::format("extended id 0x{:08X} does not fit 29 bits (cansend would send its top bits as the "
                            "frame's {} flag)", id, (id & 0x40000000) ? "remote-request" : "extended-frame"));
  auto rest = s.substr(hash + 1);
  if (!rest.empty() && (rest[0] == 'R' || rest[0] == 'r')) {
    CanFrame f;
    f.id = id;
    f.extended = extended;
    f.remote = true;
    rest.remove_prefix(1);
    if (rest.size() == 1 && rest[0] >= '0' && rest[0] <= '8') {
      f.len = static_cast<uint8_t>(rest[0] - '0');
    } else if (!rest.empty()) {
      // cansend takes the first character as the length if it is a digit 0-8, else none.
      const bool digit = rest[0] >= '0' && rest[0] <= '8';
      return fail(fmt::format("after R only one length digit 0-8 may follow (cansend would send a remote frame "
                              "of length {} and ignore '{}')",
                              digit ? rest[0] - '0' : 0, digit ? rest.substr(1) : rest));
    }
    return f;
  }
  if (!rest.empty() && rest[0] == '#') {
    rest.remove_prefix(1);
    if (rest.empty() || !is_hex_digit(rest[0])) return fail("a CAN FD frame needs one hex digit of flags after '##'");
    CanFdFrame d;
    d.id = id;
    d.extended = extended;
    d.flags = static_cast<uint8_t>(*hex(rest.substr(0, 1), "flags"));
    auto data = cansend_data(rest.substr(1), kCanFdMaxLen, "CAN FD");
    if (!data) return fail(data.error());
    std::copy(data->begin(), data->end(), d.data.begin());
    d.len = canfd_length_for(static_cast<unsigned>(data->size()));   // zero-padded, as cansend pads
    return d;
  }
  auto data = cansend_data(rest, 8, "classic CAN");
  if (!data) return fail(data.error());
  CanFrame f;
  f.id = id;
  f.extended = extended;
  f.len = static_cast<uint8_t>(data->size());
  std::copy(data->begin(), data->end(), f.data.begin());
  return f;
}

}  // namespace pd::fw
