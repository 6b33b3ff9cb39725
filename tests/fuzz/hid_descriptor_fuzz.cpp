// libFuzzer target: arbitrary bytes as a HID report descriptor, then as a report of it.
// Whatever parses must describe fields that fit their reports; every element reads back
// within its logical extent's bit width and survives a write/read round trip. With
// PD_FUZZ_RECORDING the bytes are a recording instead, which must print back to itself.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "firmware_iface/hid_descriptor.h"
#include "firmware_iface/hid_recording.h"

namespace hid = pd::fw::hid;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
#ifdef PD_FUZZ_RECORDING
  auto rec = hid::parse_recording(std::string_view(reinterpret_cast<const char*>(data), size));
  if (!rec) return 0;
  std::string text = hid::format_recording_header(*rec);
  for (const auto& r : rec->reports) text += hid::format_recorded_report(r) + "\n";
  auto again = hid::parse_recording(text);
  if (!again || again->reports != rec->reports || again->descriptor != rec->descriptor ||
      again->vendor_id != rec->vendor_id || again->product_id != rec->product_id)
    __builtin_trap();
  return 0;
#else
  // The first byte splits the input: descriptor, then a report.
  if (size < 1) return 0;
  const size_t split = std::min<size_t>(size - 1, data[0] * 2u);
  const std::span<const uint8_t> desc(data + 1, split), report(data + 1 + split, size - 1 - split);
  auto d = hid::parse_descriptor(desc);
  if (!d) {
    if (d.error().offset > desc.size()) __builtin_trap();
    return 0;
  }
  for (const hid::Field& f : d->fields) {
    const size_t bytes = d->report_size(f.kind, f.report_id);
    if (bytes > 16385 || (uint64_t{f.bit_offset} + uint64_t{f.bit_size} * f.count + 7) / 8 + (d->numbered(f.kind) ? 1 : 0) > bytes)
      __builtin_trap();
    for (uint32_t k = 0; k < std::min<uint32_t>(f.count, 64); ++k) {
      (void)f.usage_of_element(k);
      auto v = hid::read_element(f, k, report, d->uses_report_ids);
      if (v && f.bit_size < 32 && !f.is_signed() && (static_cast<uint32_t>(*v) >> f.bit_size) != 0) __builtin_trap();
      if (v) (void)f.usage_of_array_value(*v), (void)hid::normalized(f, *v), (void)hid::to_physical(f, *v);
      if (f.bit_size == 0 || f.bit_size > 32) continue;
      std::vector<uint8_t> buf(bytes, 0);
      const int64_t want = f.is_signed() ? -1 : 1;
      if (!hid::write_element(f, k, want, buf, d->uses_report_ids)) __builtin_trap();
      auto back = hid::read_element(f, k, buf, d->uses_report_ids);
      if (!back) __builtin_trap();
      const int64_t expect = f.is_signed() ? -1 : 1;
      if (*back != expect && !(f.bit_size == 1 && f.is_signed() && *back == -1)) __builtin_trap();
    }
  }
  for (const auto& it : d->items) (void)hid::item_name(it);
  return 0;
#endif
}
