#include "core/link/curve_keys.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <filesystem>
#include <sstream>

#include <fmt/format.h>
#include <zmq.h>

#include "core/io/bounded_file.h"

namespace pd::link {
namespace {

constexpr std::string_view kZ85 = "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";

std::expected<void, std::string> write_file(const std::string& path, const std::string& text, mode_t mode,
                                            bool overwrite) {
  if (!overwrite && std::filesystem::exists(path))
    return std::unexpected(fmt::format("{}: exists (give --force to replace it)", path));
  const std::string tmp = path + ".tmp";
  ::unlink(tmp.c_str());   // a left-over from a crash; never write a secret through a link placed there
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, mode);
  if (fd < 0) return std::unexpected(fmt::format("{}: cannot create: {}", tmp, std::strerror(errno)));
  ::fchmod(fd, mode);   // the umask must not widen a secret
  const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()) && ::fsync(fd) == 0;
  ::close(fd);
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    ::unlink(tmp.c_str());
    return std::unexpected(fmt::format("{}: write failed: {}", path, std::strerror(errno)));
  }
  return {};
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// "name = value" lines and bare keys, with their line numbers.
struct Line {
  int number;
  std::string name, value;
};

// A key file is a few lines; a list of operators' keys a line each. 1 MiB is some twenty
// thousand keys: anything larger is not a key file (/dev/zero, a folder, a video given by mistake).
constexpr size_t kMaxKeyFile = size_t{1} << 20;

std::expected<std::vector<Line>, std::string> read_lines(const std::string& path) {
  auto text = io::read_bounded_file(path, kMaxKeyFile, "a key file");
  if (!text) return std::unexpected(text.error());
  std::istringstream f(*text);
  std::vector<Line> out;
  std::string raw;
  for (int n = 1; std::getline(f, raw); ++n) {
    if (raw.size() > 4096) return std::unexpected(fmt::format("{}:{}: line too long for a key file", path, n));
    const std::string s = trim(raw);
    if (s.empty() || s.starts_with('#')) continue;   // not inline: '#' is a Z85 character
    // "public-key = KEY" (a key may itself hold '='), or a bare "KEY [label]".
    std::string name;
    for (const char* label : {"public-key", "secret-key"})
      if (s.starts_with(label)) name = label;
    if (!name.empty()) {
      const std::string rest = trim(s.substr(name.size()));
      if (!rest.starts_with("=")) return std::unexpected(fmt::format("{}:{}: expected '{} = KEY'", path, n, name));
      out.push_back({n, name, trim(rest.substr(1))});
    } else {
      std::istringstream words(s);
      std::string key;
      words >> key;
      out.push_back({n, "", key});
    }
  }
  return out;
}

}  // namespace

bool is_z85_key(std::string_view key) {
  if (key.size() != 40) return false;
  for (char c : key)
    if (kZ85.find(c) == std::string_view::npos) return false;
  std::array<uint8_t, 32> bin{};
  return zmq_z85_decode(bin.data(), std::string(key).c_str()) != nullptr;
}

std::expected<CurveKeyPair, std::string> generate_keypair() {
  std::array<char, 41> pub{}, sec{};
  if (zmq_curve_keypair(pub.data(), sec.data()) != 0)
    return std::unexpected(fmt::format("cannot make a CURVE key pair: {} (is libzmq built with CURVE?)",
                                       zmq_strerror(zmq_errno())));
  return CurveKeyPair{pub.data(), sec.data()};
}

std::expected<void, std::string> write_keypair(const std::string& base, const CurveKeyPair& k, bool overwrite) {
  if (!is_z85_key(k.public_key) || !is_z85_key(k.secret_key))
    return std::unexpected(std::string("not a CURVE key pair"));
  const std::string key_path = base + ".key", pub_path = base + ".pub";
  if (!overwrite)
    for (const auto& p : {key_path, pub_path})
      if (std::filesystem::exists(p)) return std::unexpected(fmt::format("{}: exists (give --force to replace it)", p));
  if (auto r = write_file(key_path,
                          fmt::format("# CURVE key pair for the PD link: keep this file secret\npublic-key = {}\n"
                                      "secret-key = {}\n",
                                      k.public_key, k.secret_key),
                          0600, overwrite);
      !r)
    return r;
  return write_file(pub_path, fmt::format("# CURVE public key for the PD link: give it to the other site\npublic-key = {}\n",
                                          k.public_key),
                    0644, overwrite);
}

std::expected<CurveKeyPair, std::string> read_keypair(const std::string& path) {
  auto lines = read_lines(path);
  if (!lines) return std::unexpected(lines.error());
  // A .pub where the .key belongs (the two sit side by side) is the likely mistake: say so,
  // rather than that others can read it, which a public key is meant to be.
  const bool has_secret = std::any_of(lines->begin(), lines->end(), [](const Line& l) { return l.name == "secret-key"; });
  const bool has_public = std::any_of(lines->begin(), lines->end(), [](const Line& l) { return l.name != "secret-key"; });
  if (!has_secret && has_public) {
    const std::string base = path.ends_with(".pub") ? path.substr(0, path.size() - 4) : std::string();
    return std::unexpected(base.empty() ? fmt::format("{}: this is a public key, not a key pair: give the secret key, "
                                                      "the .key file pd-diag keygen wrote beside its .pub",
                                                      path)
                                        : fmt::format("{}: this is a public key; give the secret key {}.key", path, base));
  }
  struct stat st{};
  if (::stat(path.c_str(), &st) == 0 && (st.st_mode & 077))
    return std::unexpected(fmt::format("{}: others can read this secret key (mode {:o}): chmod 600 it, or make a new "
                                       "pair if it may have leaked",
                                       path, st.st_mode & 0777));
  CurveKeyPair k;
  for (const auto& l : *lines) {
    std::string* slot = l.name == "public-key" ? &k.public_key : l.name == "secret-key" ? &k.secret_key : nullptr;
    if (!slot) return std::unexpected(fmt::format("{}:{}: expected 'public-key = KEY' or 'secret-key = KEY'", path, l.number));
    if (!is_z85_key(l.value))
      return std::unexpected(fmt::format("{}:{}: {} is not a 40-character Z85 key", path, l.number, l.name));
    *slot = l.value;
  }
  if (k.secret_key.empty()) return std::unexpected(fmt::format("{}: no secret-key (a .pub file? give the .key file)", path));
  std::array<char, 41> derived{};
  if (zmq_curve_public(derived.data(), k.secret_key.c_str()) != 0)
    return std::unexpected(fmt::format("{}: cannot derive the public key: {}", path, zmq_strerror(zmq_errno())));
  if (k.public_key.empty()) k.public_key = derived.data();
  if (k.public_key != derived.data())
    return std::unexpected(fmt::format("{}: the public-key is not the secret-key's (the file was edited?)", path));
  return k;
}

std::expected<std::vector<std::string>, std::string> read_public_keys(const std::string& path) {
  auto lines = read_lines(path);
  if (!lines) return std::unexpected(lines.error());
  std::vector<std::string> keys;
  for (const auto& l : *lines) {
    if (l.name == "secret-key") continue;   // a .key file also names its public key
    if (!l.name.empty() && l.name != "public-key")
      return std::unexpected(fmt::format("{}:{}: expected a key or 'public-key = KEY', not '{}'", path, l.number, l.name));
    if (!is_z85_key(l.value))
      return std::unexpected(fmt::format("{}:{}: '{}' is not a 40-character Z85 key", path, l.number, l.value));
    keys.push_back(l.value);
  }
  if (keys.empty()) return std::unexpected(fmt::format("{}: no public key in it", path));
  return keys;
}

}  // namespace pd::link
