// libFuzzer target: arbitrary command lines (the input split at NUL bytes into arguments)
// against console/common/cli.h's parser, with a flag of every kind the programs use: a
// number, a text, a switch, a seed, a size and the mode (console/sim/rig_config.h). Properties:
//  - nothing is thrown out of the parser; it returns the positional arguments, or one error
//    that names the argument it is about ("--FLAG: ..." or "ARG: unexpected argument");
//  - it agrees with a plain reading of the same arguments: the same positional arguments,
//    or the same first error; each flag holds the value of its last occurrence, and a flag
//    not given keeps its default;
//  - what parse_double, parse_int and parse_size accept lies within their bounds and prints
//    back to text that parses to the same value.
// Seeds: a few command lines as the programs take them (written by run_fuzz.sh).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <expected>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "console/common/cli.h"
#include "console/sim/rig_config.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

using namespace pd;

struct Values {
  double gain = -7;
  std::string name = "unset";
  bool verbose = false;
  uint64_t seed = 77;
  int width = -1, height = -1;
  std::optional<predict::Mode> mode = predict::Mode::Delayed;
  bool operator==(const Values&) const = default;
};

std::vector<cli::Flag> flags_for(Values& v) {
  return {cli::number_flag("gain", "a number", v.gain, -2.5, 1e6), cli::text_flag("name", "a text", v.name),
          cli::switch_flag("verbose", "a switch", v.verbose), cli::seed_flag("seed", "a seed", v.seed),
          cli::size_flag("size", "a size", v.width, v.height, 1, 8192), sim::mode_flag(v.mode)};
}

void check_number_helpers(const std::string& s) {
  if (auto d = cli::parse_double(s, -1e9, 1e9)) {
    PD_FUZZ_CHECK(std::isfinite(*d) && *d >= -1e9 && *d <= 1e9, "parse_double within its bounds");
    auto again = cli::parse_double(fmt::format("{}", *d), -1e9, 1e9);
    PD_FUZZ_CHECK(again && *again == *d, "parse_double's value prints back");
  } else {
    PD_FUZZ_CHECK(!d.error().empty(), "parse_double says why");
  }
  if (auto i = cli::parse_int(s, -1000000, INT64_MAX)) {
    PD_FUZZ_CHECK(*i >= -1000000, "parse_int within its bounds");
    auto again = cli::parse_int(std::to_string(*i), -1000000, INT64_MAX);
    PD_FUZZ_CHECK(again && *again == *i, "parse_int's value prints back");
  }
  if (auto z = cli::parse_size(s, 0, 65536)) {
    PD_FUZZ_CHECK(z->first >= 0 && z->first <= 65536 && z->second >= 0 && z->second <= 65536, "parse_size within its bounds");
    auto again = cli::parse_size(fmt::format("{}x{}", z->first, z->second), 0, 65536);
    PD_FUZZ_CHECK(again && *again == *z, "parse_size's value prints back");
  }
}

// The same arguments read plainly: the positional ones, or the first error.
std::expected<std::vector<std::string>, std::string> reference(const std::vector<std::string>& args, Values& v) {
  std::vector<std::string> positional;
  for (size_t i = 0; i < args.size(); ++i) {
    if (!args[i].starts_with("--")) {
      positional.push_back(args[i]);
      continue;
    }
    std::string name = args[i].substr(2), value;
    const auto eq = name.find('=');
    const bool inline_value = eq != std::string::npos;
    if (inline_value) value = name.substr(eq + 1), name.resize(eq);
    static const std::vector<std::string> known = {"gain", "name", "verbose", "seed", "size", "mode"};
    if (std::find(known.begin(), known.end(), name) == known.end())
      return std::unexpected(fmt::format("--{}: unknown flag (see --help)", name));
    if (name == "verbose") {
      if (inline_value) return std::unexpected(fmt::format("--{}: takes no value", name));
      v.verbose = true;
      continue;
    }
    if (!inline_value) {
      if (i + 1 >= args.size()) return std::unexpected(fmt::format("--{}: needs a value", name));
      value = args[++i];
    }
    auto fail = [&](const std::string& why) { return std::unexpected(fmt::format("--{}: {}", name, why)); };
    if (name == "gain") {
      auto d = cli::parse_double(value, -2.5, 1e6);
      if (!d) return fail(d.error());
      v.gain = *d;
    } else if (name == "name") {
      if (value.empty()) return fail("needs a value");
      v.name = value;
    } else if (name == "seed") {
      auto s = cli::parse_int(value, 0, INT64_MAX);
      if (!s) return fail(s.error());
      v.seed = static_cast<uint64_t>(*s);
    } else if (name == "size") {
      auto z = cli::parse_size(value, 1, 8192);
      if (!z) return fail(z.error());
      v.width = z->first, v.height = z->second;
    } else {
      if (value == "auto") v.mode.reset();
      else if (value == "plane") v.mode = predict::Mode::Plane;
      else if (value == "structure") v.mode = predict::Mode::Structure;
      else if (value == "model") v.mode = predict::Mode::Model;
      else return fail(fmt::format("'{}' is not auto, plane, structure or model", value));
    }
  }
  return positional;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<std::string> args;
  std::string cur;
  for (size_t i = 0; i < size; ++i) {
    if (data[i] == 0) {
      args.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(static_cast<char>(data[i]));
    }
  }
  if (size) args.push_back(cur);
  if (args.size() > 64) return 0;

  Values got, want;
  std::expected<std::vector<std::string>, std::string> r;
  try {
    r = cli::parse_mixed(args, flags_for(got));
  } catch (...) {
    PD_FUZZ_CHECK(false, "nothing is thrown out of the parser");
  }
  const auto ref = reference(args, want);
  if (!r) {
    const std::string& e = r.error();
    bool names_one = false;
    for (const auto& a : args)
      if (a.starts_with("--") && e.starts_with(a.substr(0, a.find('=')) + ": ")) names_one = true;
    PD_FUZZ_CHECK(names_one, "the error names the flag it is about");
    PD_FUZZ_CHECK(!ref && ref.error() == e, "the same first error as a plain reading");
  } else {
    PD_FUZZ_CHECK(ref && *ref == *r, "the same positional arguments as a plain reading");
    PD_FUZZ_CHECK(got == want, "each flag holds its last value; the others their defaults");
  }

  // The program form: argv with the program's name first; positional arguments are errors.
  std::vector<char*> argv{const_cast<char*>("prog")};
  for (auto& a : args) argv.push_back(a.data());
  Values v;
  auto p = cli::parse(static_cast<int>(argv.size()), argv.data(), flags_for(v));
  if (r && r->empty()) PD_FUZZ_CHECK(p.has_value() && v == got, "parse agrees with parse_mixed");
  if (r && !r->empty()) PD_FUZZ_CHECK(!p && p.error() == r->front() + ": unexpected argument (flags start with --)",
                                      "a positional argument is named in the error");
  if (!r) PD_FUZZ_CHECK(!p && p.error() == r.error(), "parse fails as parse_mixed");
  (void)cli::usage("prog", "summary", flags_for(v));
  for (const auto& a : args) check_number_helpers(a.starts_with("--") && a.find('=') != std::string::npos ? a.substr(a.find('=') + 1) : a);
  return 0;
}
