#include "firmware_iface/rmp_traffic.h"

#include <algorithm>
#include <fmt/format.h>
#include <variant>
#include <vector>

namespace pd::fw::rmp {
namespace {

// One value of a message: its JSON key, its label and unit for people, and the value.
struct Field {
  std::string key;      // JSON key, the unit in its name: "pitch_deg"
  std::string label;    // "pitch"
  std::string unit;     // "deg", or empty
  std::variant<double, int64_t, std::string> value;
  int decimals = 3;     // for the text form of a double
};

Field num(std::string key, std::string label, std::string unit, double v, int decimals = 3) {
  return {std::move(key), std::move(label), std::move(unit), v, decimals};
}
Field integer(std::string key, std::string label, int64_t v) { return {std::move(key), std::move(label), "", v}; }
Field text(std::string key, std::string label, std::string v) {
  return {std::move(key), std::move(label), "", std::move(v)};
}

std::vector<Field> status_fields(const RmpStatusMessage& s) {
  return std::visit(
      [](const auto& v) -> std::vector<Field> {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, RmpHeader>)
          return {integer("build_id", "build", v.build_id)};
        else if constexpr (std::is_same_v<T, RmpAttitude>)
          return {num("pitch_deg", "pitch", "deg", v.pitch_deg), num("pitch_rate_deg_s", "pitch rate", "deg/s", v.pitch_rate_deg_s),
                  num("roll_deg", "roll", "deg", v.roll_deg), num("roll_rate_deg_s", "roll rate", "deg/s", v.roll_rate_deg_s)};
        else if constexpr (std::is_same_v<T, RmpWheelRates>)
          return {num("left_m_s", "left", "m/s", v.left_m_s), num("right_m_s", "right", "m/s", v.right_m_s),
                  num("yaw_rate_deg_s", "yaw rate", "deg/s", v.yaw_rate_deg_s), integer("frame", "frame", v.frame_counter)};
        else if constexpr (std::is_same_v<T, RmpWheelTravel>)
          return {num("left_m", "left", "m", v.left_m, 4), num("right_m", "right", "m", v.right_m, 4)};
        else if constexpr (std::is_same_v<T, RmpBodyTravel>)
          return {num("fore_aft_m", "fore-aft", "m", v.fore_aft_m, 4), num("yaw_deg", "yaw", "deg", v.yaw_deg)};
        else if constexpr (std::is_same_v<T, RmpTorques>)
          return {num("left_nm", "left", "N m", v.left_nm), num("right_nm", "right", "N m", v.right_nm)};
        else if constexpr (std::is_same_v<T, RmpPower>)
          return {text("mode", "mode", mode_name(v.mode)), text("gain", "gain", gain_name(v.gain)),
                  num("ui_battery_v", "UI battery", "V", v.ui_battery_v, 2),
                  num("base_battery_v", "base battery", "V", v.base_battery_v, 2)};
        else if constexpr (std::is_same_v<T, RmpCommandEcho>)
          return {num("velocity_m_s", "velocity", "m/s", v.velocity_m_s),
                  num("yaw_rate_deg_s", "turn", "deg/s", v.yaw_rate_deg_s)};
        else if constexpr (std::is_same_v<T, RmpCuStatus>)
          return {integer("word1", "word1", v.word1), integer("word2", "word2", v.word2),
                  text("flags", "flags", [&] {
                    std::string a = word1_flags(v.word1), b = word2_flags(v.word2);
                    return a.empty() ? b : b.empty() ? a : a + "; " + b;
                  }())};
        else
          return {};
      },
      s);
}

std::vector<Field> fields(const RmpMessage& m) {
  if (m.kind == MessageKind::Shutdown) return {};
  if (m.kind != MessageKind::Command) return status_fields(m.status);
  std::vector<Field> out{num("velocity_m_s", "velocity", "m/s", m.command.velocity_m_s),
                         num("yaw_rate_deg_s", "turn", "deg/s", m.command.yaw_rate_deg_s),
                         integer("velocity_counts", "velocity counts", m.command_counts[0]),
                         integer("turn_counts", "turn counts", m.command_counts[1])};
  if (m.command.config != ConfigCommand::None) {
    out.push_back(text("config", "config", config_name(m.command.config)));
    out.push_back(integer("config_arg", "arg", m.command.config_arg));
  }
  return out;
}

std::string value_text(const Field& f) {
  if (auto d = std::get_if<double>(&f.value)) return fmt::format("{:.{}f}", *d, f.decimals);
  if (auto i = std::get_if<int64_t>(&f.value)) return fmt::format("{}", *i);
  return std::get<std::string>(f.value);
}

std::string json_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}

std::string value_json(const Field& f) {
  if (auto d = std::get_if<double>(&f.value)) return fmt::format("{}", *d);
  if (auto i = std::get_if<int64_t>(&f.value)) return fmt::format("{}", *i);
  return fmt::format("\"{}\"", json_escape(std::get<std::string>(f.value)));
}

MessageKind kind_of(const RmpStatusMessage& s) {
  static constexpr MessageKind kKinds[] = {MessageKind::Header,      MessageKind::Attitude, MessageKind::WheelRates,
                                           MessageKind::WheelTravel, MessageKind::BodyTravel, MessageKind::Torques,
                                           MessageKind::Power,       MessageKind::CommandEcho, MessageKind::CuStatus};
  return kKinds[s.index()];
}

}  // namespace

const char* kind_name(MessageKind k) {
  switch (k) {
    case MessageKind::Header: return "header";
    case MessageKind::Attitude: return "attitude";
    case MessageKind::WheelRates: return "wheel rates";
    case MessageKind::WheelTravel: return "wheel travel";
    case MessageKind::BodyTravel: return "body travel";
    case MessageKind::Torques: return "torques";
    case MessageKind::Power: return "power";
    case MessageKind::CommandEcho: return "command echo";
    case MessageKind::CuStatus: return "cu status";
    case MessageKind::Command: return "command";
    case MessageKind::Shutdown: return "shutdown";
  }
  return "?";
}

std::expected<RmpMessage, std::string> describe(const CanFrame& f, RmpModel model) {
  RmpMessage m;
  m.id = f.id;
  m.model = model;
  if (!f.extended && !f.error && f.id == kShutdownId) {
    auto s = decode_shutdown(f);
    if (!s) return std::unexpected(s.error());
    m.kind = MessageKind::Shutdown;
    return m;
  }
  if (!f.extended && !f.error && f.id == kCommandId) {
    auto c = decode_command(f, model);
    if (!c) return std::unexpected(c.error());
    m.kind = MessageKind::Command;
    m.command = *c;
    m.command_counts = *command_counts(f);
    return m;
  }
  auto s = decode_status(f, model);
  if (!s) return std::unexpected(s.error());
  m.status = *s;
  m.kind = kind_of(*s);
  return m;
}

std::string to_text(const RmpMessage& m) {
  const bool to_rmp = m.kind == MessageKind::Command || m.kind == MessageKind::Shutdown;
  std::string out = fmt::format("{}: {}", to_rmp ? "host -> RMP" : "RMP -> host", kind_name(m.kind));
  const auto fs = fields(m);
  for (size_t i = 0; i < fs.size(); ++i) {
    const Field& f = fs[i];
    if (f.key == "flags" && std::get<std::string>(f.value).empty()) continue;
    out += fmt::format("{}{} {}{}{}", i == 0 ? ": " : ", ", f.label, value_text(f), f.unit.empty() ? "" : " ",
                       f.unit);
  }
  return out;
}

std::string to_json(const RmpMessage& m) {
  std::string kind = kind_name(m.kind);
  std::replace(kind.begin(), kind.end(), ' ', '_');
  std::string out =
      fmt::format(R"({{"id":"0x{:03X}","kind":"{}","model":"{}")", m.id, kind, model_name(m.model));
  for (const Field& f : fields(m)) out += fmt::format(R"(,"{}":{})", f.key, value_json(f));
  return out + "}";
}

}  // namespace pd::fw::rmp
