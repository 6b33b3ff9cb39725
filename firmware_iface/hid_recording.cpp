#include "firmware_iface/hid_recording.h"

#include <charconv>

#include <fmt/format.h>

namespace pd::fw::hid {
namespace {

// A quoted string: printable ASCII, with \" and \\ escaped.
std::string quote(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += (c >= 0x20 && c < 0x7F) ? c : '?';
  }
  return out + "\"";
}

std::expected<std::string, std::string> unquote(std::string_view& s) {
  if (s.empty() || s[0] != '"') return std::unexpected(std::string("expected a quoted string"));
  std::string out;
  for (size_t i = 1; i < s.size(); ++i) {
    if (s[i] == '\\' && i + 1 < s.size()) {
      out += s[++i];
    } else if (s[i] == '"') {
      s.remove_prefix(i + 1);
      return out;
    } else {
      out += s[i];
    }
  }
  return std::unexpected(std::string("unterminated quoted string"));
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

bool take(std::string_view& s, std::string_view word) {
  s = trim(s);
  if (!s.starts_with(word)) return false;
  s.remove_prefix(word.size());
  return true;
}

}  // namespace

std::string to_hex(std::span<const uint8_t> bytes) {
  static constexpr char kDigits[] = "0123456789ABCDEF";
  std::string out(bytes.size() * 2, '0');
  for (size_t i = 0; i < bytes.size(); ++i) {
    out[2 * i] = kDigits[bytes[i] >> 4];
    out[2 * i + 1] = kDigits[bytes[i] & 0xF];
  }
  return out;
}

std::expected<std::vector<uint8_t>, std::string> from_hex(std::string_view hex) {
  if (hex.size() % 2) return std::unexpected(fmt::format("{} hex digits: an odd number", hex.size()));
  std::vector<uint8_t> out(hex.size() / 2);
  for (size_t i = 0; i < out.size(); ++i) {
    auto [p, ec] = std::from_chars(hex.data() + 2 * i, hex.data() + 2 * i + 2, out[i], 16);
    if (ec != std::errc{} || p != hex.data() + 2 * i + 2)
      return std::unexpected(fmt::format("'{}' at character {} is not a hex byte", hex.substr(2 * i, 2), 2 * i));
  }
  return out;
}

std::string format_recording_header(const Recording& r) {
  return fmt::format("# pd-hid-recording {}\n# device {:04x}:{:04x} serial {} product {}\n# descriptor {}\n",
                     kRecordingVersion, r.vendor_id, r.product_id, quote(r.serial), quote(r.product),
                     to_hex(r.descriptor));
}

std::string format_recorded_report(const RecordedReport& r) {
  const int64_t s = r.time_us / 1000000, us = r.time_us % 1000000;
  return fmt::format("({}.{:06d}) {}", s, us, to_hex(r.bytes));
}

std::expected<Recording, std::string> parse_recording(std::string_view text) {
  Recording rec;
  int line_no = 0;
  int header = 0;   // header lines seen
  int64_t last_time = -1;
  while (!text.empty()) {
    const size_t nl = text.find('\n');
    std::string_view line = trim(text.substr(0, nl));
    text.remove_prefix(nl == std::string_view::npos ? text.size() : nl + 1);
    ++line_no;
    auto fail = [&](std::string m) { return std::unexpected(fmt::format("line {}: {}", line_no, m)); };
    if (header < 3) {
      if (header == 0) {
        int version = 0;
        if (!take(line, "# pd-hid-recording")) return fail("not a pd-hid-recording (first line must be '# pd-hid-recording 1')");
        line = trim(line);
        auto [p, ec] = std::from_chars(line.data(), line.data() + line.size(), version);
        if (ec != std::errc{} || p != line.data() + line.size()) return fail("recording version is not a number");
        if (version != kRecordingVersion)
          return fail(fmt::format("recording version {}; this build reads version {}", version, kRecordingVersion));
      } else if (header == 1) {
        if (!take(line, "# device")) return fail("expected '# device VVVV:PPPP serial \"...\" product \"...\"'");
        line = trim(line);
        if (line.size() < 9 || line[4] != ':') return fail("device id is not VVVV:PPPP");
        auto v = from_hex(line.substr(0, 4));
        auto p = from_hex(line.substr(5, 4));
        if (!v || !p) return fail("device id is not VVVV:PPPP in hex");
        rec.vendor_id = static_cast<uint16_t>((*v)[0] << 8 | (*v)[1]);
        rec.product_id = static_cast<uint16_t>((*p)[0] << 8 | (*p)[1]);
        line.remove_prefix(9);
        if (!take(line, "serial")) return fail("expected 'serial \"...\"'");
        line = trim(line);
        auto serial = unquote(line);
        if (!serial) return fail("serial: " + serial.error());
        rec.serial = *serial;
        if (!take(line, "product")) return fail("expected 'product \"...\"'");
        line = trim(line);
        auto product = unquote(line);
        if (!product) return fail("product: " + product.error());
        rec.product = *product;
      } else {
        if (!take(line, "# descriptor")) return fail("expected '# descriptor HEX'");
        auto d = from_hex(trim(line));
        if (!d) return fail("descriptor: " + d.error());
        if (d->empty()) return fail("descriptor is empty");
        rec.descriptor = std::move(*d);
      }
      ++header;
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    if (line[0] != '(') return fail("expected '(SECONDS.MICROS) HEX'");
    const size_t close = line.find(')');
    if (close == std::string_view::npos) return fail("unterminated time stamp");
    const std::string_view stamp = line.substr(1, close - 1);
    const size_t dot = stamp.find('.');
    if (dot == std::string_view::npos || stamp.size() - dot - 1 != 6) return fail("time stamp is not SECONDS.MICROS (6 digits)");
    int64_t s = 0, us = 0;
    auto r1 = std::from_chars(stamp.data(), stamp.data() + dot, s);
    auto r2 = std::from_chars(stamp.data() + dot + 1, stamp.data() + stamp.size(), us);
    if (r1.ec != std::errc{} || r1.ptr != stamp.data() + dot || r2.ec != std::errc{} ||
        r2.ptr != stamp.data() + stamp.size() || s < 0 || us < 0)
      return fail(fmt::format("time stamp '{}' is not SECONDS.MICROS", stamp));
    if (s > INT64_MAX / 1000000 - 1) return fail("time stamp out of range");
    RecordedReport r;
    r.time_us = s * 1000000 + us;
    if (r.time_us < last_time) return fail(fmt::format("time stamp {} goes back in time", stamp));
    last_time = r.time_us;
    auto bytes = from_hex(trim(line.substr(close + 1)));
    if (!bytes) return fail("report: " + bytes.error());
    if (bytes->empty()) return fail("empty report");
    r.bytes = std::move(*bytes);
    rec.reports.push_back(std::move(r));
  }
  if (header < 3) return std::unexpected(fmt::format("line {}: the recording ends inside its header", line_no));
  return rec;
}

}  // namespace pd::fw::hid
