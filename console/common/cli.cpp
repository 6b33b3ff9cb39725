#include "console/common/cli.h"

#include <charconv>
#include <cmath>

#include <fmt/format.h>

namespace pd::cli {

std::expected<std::vector<std::string>, std::string> parse_mixed(const std::vector<std::string>& args,
                                                                 const std::vector<Flag>& flags) {
  std::vector<std::string> positional;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg.rfind("--", 0) != 0) {
      positional.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2), value;
    bool has_inline = false;
    if (const auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_inline = true;
    }
    const Flag* flag = nullptr;
    for (const auto& f : flags)
      if (f.name == name) flag = &f;
    if (!flag) return std::unexpected(fmt::format("--{}: unknown flag (see --help)", name));
    if (flag->takes_value && !has_inline) {
      if (i + 1 >= args.size()) return std::unexpected(fmt::format("--{}: needs a value", name));
      value = args[++i];
    } else if (!flag->takes_value && has_inline) {
      return std::unexpected(fmt::format("--{}: takes no value", name));
    }
    if (auto r = flag->apply(value); !r) return std::unexpected(fmt::format("--{}: {}", name, r.error()));
  }
  return positional;
}

std::expected<void, std::string> parse(int argc, char** argv, const std::vector<Flag>& flags) {
  auto positional = parse_mixed(std::vector<std::string>(argv + 1, argv + argc), flags);
  if (!positional) return std::unexpected(positional.error());
  if (!positional->empty())
    return std::unexpected(fmt::format("{}: unexpected argument (flags start with --)", positional->front()));
  return {};
}

std::string usage(const std::string& program, const std::string& summary, const std::vector<Flag>& flags) {
  std::string out = fmt::format("usage: {} [flags]\n{}\n\nflags:\n", program, summary);
  for (const auto& f : flags)
    out += fmt::format("  --{:<16} {}\n", f.name + (f.takes_value ? " V" : ""), f.help);
  return out;
}

Flag number_flag(std::string name, std::string help, double& target, double min, double max) {
  return {std::move(name), true, std::move(help), [&target, min, max](const std::string& v) -> std::expected<void, std::string> {
            auto d = parse_double(v, min, max);
            if (!d) return std::unexpected(d.error());
            target = *d;
            return {};
          }};
}

Flag text_flag(std::string name, std::string help, std::string& target) {
  return {std::move(name), true, std::move(help), [&target](const std::string& v) -> std::expected<void, std::string> {
            if (v.empty()) return std::unexpected(std::string("needs a value"));
            target = v;
            return {};
          }};
}

Flag switch_flag(std::string name, std::string help, bool& target) {
  return {std::move(name), false, std::move(help), [&target](const std::string&) -> std::expected<void, std::string> {
            target = true;
            return {};
          }};
}

Flag seed_flag(std::string name, std::string help, uint64_t& target) {
  return {std::move(name), true, std::move(help), [&target](const std::string& v) -> std::expected<void, std::string> {
            auto s = parse_int(v, 0, INT64_MAX);
            if (!s) return std::unexpected(s.error());
            target = static_cast<uint64_t>(*s);
            return {};
          }};
}

Flag size_flag(std::string name, std::string help, int& width, int& height, int min, int max) {
  return {std::move(name), true, std::move(help),
          [&width, &height, min, max](const std::string& v) -> std::expected<void, std::string> {
            auto s = parse_size(v, min, max);
            if (!s) return std::unexpected(s.error());
            width = s->first, height = s->second;
            return {};
          }};
}

std::expected<double, std::string> parse_double(const std::string& s, double min, double max) {
  double v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || !std::isfinite(v))
    return std::unexpected(fmt::format("expected a number, got '{}'", s));
  if (v < min || v > max) return std::unexpected(fmt::format("{} is outside [{}, {}]", s, min, max));
  return v;
}

std::expected<int64_t, std::string> parse_int(const std::string& s, int64_t min, int64_t max) {
  int64_t v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size()) return std::unexpected(fmt::format("expected an integer, got '{}'", s));
  if (v < min || v > max) return std::unexpected(fmt::format("{} is outside [{}, {}]", s, min, max));
  return v;
}

std::expected<std::pair<int, int>, std::string> parse_size(const std::string& s, int min, int max) {
  const auto x = s.find('x');
  if (x == std::string::npos) return std::unexpected(fmt::format("expected WxH, got '{}'", s));
  auto w = parse_int(s.substr(0, x), min, max);
  auto h = parse_int(s.substr(x + 1), min, max);
  if (!w || !h) return std::unexpected(fmt::format("expected WxH with each in [{}, {}], got '{}'", min, max, s));
  return std::pair<int, int>{static_cast<int>(*w), static_cast<int>(*h)};
}

}  // namespace pd::cli
