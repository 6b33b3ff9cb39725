// libFuzzer target: arbitrary text as the configuration files people hand the programs: the
// simulated rig's (`pd-sim --config FILE`, console/sim/rig_config.h) and the 6-DOF masters'
// axis mapping (`--master-config FILE`, console/common/master_config.h), each read from a file
// as the programs read it. Input: mode byte (bit 0: the master mapping, for the device whose
// vendor and product ids are bytes 1-4; else the rig), then the file. Properties:
//  - the read fails with a message that starts with the file's name, or returns a config;
//  - rig: the config is the defaults with exactly what the file says over them (the file
//    merged onto --print-config's output equals the config printed), and it prints
//    (--print-config) to a file that reads back to the same config;
//  - master: the config passes its own validate() and holds exactly the values of the entry
//    that applies to the device (the exact id, else vendor:*, else "default").
// Seeds (PD_FUZZ_SEEDS=DIR): the rig's defaults as printed, a partial rig file, the master
// mapping of the header's example.
#include <cstddef>
#include <cstdint>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "console/common/master_config.h"
#include "console/sim/rig_config.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

using nlohmann::json;

void write_seeds() {
  pd::fuzz::write_seed("seed1", std::string(1, '\0') + pd::sim::to_json(pd::sim::RigConfig{}).dump(2));
  pd::fuzz::write_seed("seed2", std::string("\x00", 1) + R"({"camera": {"fps": 60}, "link": {"jpeg_quality": 0}, "recon": {"enabled": false}})");
  pd::fuzz::write_seed("seed3", std::string("\x01\x6f\x25\x35\xc6", 5) + R"({"devices": {
  "256f:c635": {"axes": {"vx": "+X", "vy": "-Z", "vz": "+Y", "wx": "+Rx", "wy": "-Rz", "wz": "+Ry"},
                "gain": {"vx": 1.0}, "dead_band": 0.08, "clutch_button": 1},
  "046d:*": {"dead_band": 0.1},
  "default": {"clutch_button": 0}}})");
  pd::fuzz::write_seed("seed4", std::string("\x01\x6d\x04\x26\xc6", 5) + R"({"devices": {"046d:*": {"gain": {"wz": 2.5}, "clutch_button": 2}}})");
}

void rig(const std::string& path) {
  auto c = pd::sim::load_rig_config(path);
  if (!c) {
    PD_FUZZ_CHECK(c.error().starts_with(path + ": "), "a refusal starts with the file's name");
    return;
  }
  const json printed = pd::sim::to_json(*c);
  // Exactly what the file says over the defaults (numbers compare by value: 50 == 50.0).
  json merged = pd::sim::to_json(pd::sim::RigConfig{});
  merged.merge_patch(json::parse(pd::fuzz::read_bytes(path)));
  if (merged != printed) std::fprintf(stderr, "merged %s\nprinted %s\n", merged.dump().c_str(), printed.dump().c_str());
  PD_FUZZ_CHECK(merged == printed, "the config is the defaults with what the file says");
  const std::string again = (pd::fuzz::scratch() / "printed.json").string();
  pd::fuzz::write_bytes(again, printed.dump(2));
  auto back = pd::sim::load_rig_config(again);
  if (!back) std::fprintf(stderr, "%s\n", back.error().c_str());
  PD_FUZZ_CHECK(back.has_value(), "the printed config reads back");
  PD_FUZZ_CHECK(pd::sim::to_json(*back).dump() == printed.dump(), "the printed config reads back the same");
}

void master(const std::string& path, uint16_t vendor, uint16_t product) {
  auto c = pd::console::load_master_config(path, vendor, product);
  if (!c) {
    PD_FUZZ_CHECK(c.error().starts_with(path + ": "), "a refusal starts with the file's name");
    return;
  }
  PD_FUZZ_CHECK(c->validate().has_value(), "the config passes its own validation");
  // The entry that applies, read here independently.
  const json j = json::parse(pd::fuzz::read_bytes(path));
  const json* entry = nullptr;
  if (j.contains("devices"))
    for (const std::string& k :
         {fmt::format("{:04x}:{:04x}", vendor, product), fmt::format("{:04x}:*", vendor), std::string("default")})
      if (j["devices"].contains(k)) {
        entry = &j["devices"][k];
        break;
      }
  auto want = pd::drivers::Hid6DofConfig::for_3dconnexion();
  if (entry) {
    static const char* const axes[] = {"vx", "vy", "vz", "wx", "wy", "wz"};
    static const char* const sources[] = {"X", "Y", "Z", "Rx", "Ry", "Rz"};
    for (size_t i = 0; i < 6; ++i) {
      if (entry->contains("axes") && (*entry)["axes"].contains(axes[i])) {
        const std::string s = (*entry)["axes"][axes[i]].get<std::string>();
        want.axes[i].sign = s[0] == '+' ? 1.0 : -1.0;
        for (uint16_t u = 0; u < 6; ++u)
          if (s.substr(1) == sources[u]) want.axes[i].source = static_cast<uint16_t>(0x30 + u);
      }
      if (entry->contains("gain") && (*entry)["gain"].contains(axes[i]))
        want.axes[i].gain = (*entry)["gain"][axes[i]].get<double>();
    }
    if (entry->contains("dead_band")) want.dead_band = (*entry)["dead_band"].get<double>();
    if (entry->contains("clutch_button")) {
      const json& b = (*entry)["clutch_button"];
      // As the file says it, whatever its size: a value that does not fit must be refused.
      PD_FUZZ_CHECK(b.is_number_integer() &&
                        (b.is_number_unsigned() ? b.get<uint64_t>() == static_cast<uint64_t>(c->clutch_button)
                                                : b.get<int64_t>() == c->clutch_button),
                    "clutch_button is the file's value");
      want.clutch_button = c->clutch_button;
    }
  }
  for (size_t i = 0; i < 6; ++i)
    PD_FUZZ_CHECK(c->axes[i].source == want.axes[i].source && c->axes[i].sign == want.axes[i].sign &&
                      c->axes[i].gain == want.axes[i].gain,
                  "the axes are the entry's");
  PD_FUZZ_CHECK(c->dead_band == want.dead_band && c->clutch_button == want.clutch_button, "the entry's values");
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (pd::fuzz::seed_dir()) {
    write_seeds();
    std::exit(0);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const std::string path = (pd::fuzz::scratch() / "config.json").string();
  if (data[0] & 1) {
    if (size < 5) return 0;
    pd::fuzz::write_bytes(path, data + 5, size - 5);
    master(path, static_cast<uint16_t>(data[1] | (data[2] << 8)), static_cast<uint16_t>(data[3] | (data[4] << 8)));
  } else {
    pd::fuzz::write_bytes(path, data + 1, size - 1);
    rig(path);
  }
  return 0;
}
