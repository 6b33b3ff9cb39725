#pragma once
// Command-line parsing shared by the programs: `--flag VALUE` or `--flag=VALUE`, typed
// values, and a one-line error naming the flag (the programs exit 2 on it).
#include <cstdint>
#include <expected>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace pd::cli {

struct Flag {
  std::string name;   // without the dashes
  bool takes_value = true;
  std::string help;
  // Parses and stores the value; returns an error text (without the flag name) on bad input.
  std::function<std::expected<void, std::string>(const std::string&)> apply;
};

// Returns "--name: what is wrong" on the first bad argument.
std::expected<void, std::string> parse(int argc, char** argv, const std::vector<Flag>& flags);
// The same for subcommands that also take positional arguments (anything not starting with
// "--", in order); returns them.
std::expected<std::vector<std::string>, std::string> parse_mixed(const std::vector<std::string>& args,
                                                                 const std::vector<Flag>& flags);
std::string usage(const std::string& program, const std::string& summary, const std::vector<Flag>& flags);

// Flags that store a typed value into `target` (which must outlive the parse).
Flag number_flag(std::string name, std::string help, double& target, double min, double max);
Flag text_flag(std::string name, std::string help, std::string& target);   // not empty
Flag switch_flag(std::string name, std::string help, bool& target);        // no value: sets true
Flag seed_flag(std::string name, std::string help, uint64_t& target);
Flag size_flag(std::string name, std::string help, int& width, int& height, int min, int max);

std::expected<double, std::string> parse_double(const std::string& s, double min, double max);
std::expected<int64_t, std::string> parse_int(const std::string& s, int64_t min, int64_t max);
// "WxH"
std::expected<std::pair<int, int>, std::string> parse_size(const std::string& s, int min, int max);

}  // namespace pd::cli
