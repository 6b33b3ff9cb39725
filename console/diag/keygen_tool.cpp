// pd-diag keygen: CURVE key pairs for the link. The remote site lists its operators' .pub
// files; each console gets the remote's .pub.
#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include <fmt/format.h>

#include "console/common/cli.h"
#include "console/diag/diag_tools.h"
#include "core/link/curve_keys.h"

namespace pd::diag {
namespace {

// The folders above BASE that are missing, made as `mkdir -p` would but private (0700): they
// hold a secret key. Returns the ones made, outermost first, for the message.
std::expected<std::vector<std::string>, std::string> make_key_folders(const std::filesystem::path& folder) {
  std::vector<std::filesystem::path> missing;
  std::error_code ec;
  for (auto p = folder; !p.empty() && !std::filesystem::exists(p, ec); p = p.parent_path()) {
    missing.push_back(p);
    if (p == p.parent_path()) break;
  }
  std::vector<std::string> made;
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    if (::mkdir(it->c_str(), 0700) != 0 && errno != EEXIST)
      return std::unexpected(fmt::format("{}: cannot create the folder: {}", it->string(), std::strerror(errno)));
    ::chmod(it->c_str(), 0700);   // the umask must not narrow it so that the owner cannot write
    made.push_back(it->string());
  }
  return made;
}

}  // namespace

int keygen_tool(const std::vector<std::string>& args) {
  bool force = false, print = false;
  const std::vector<cli::Flag> flags = {
      {"force", false, "replace an existing key pair",
       [&](const std::string&) -> std::expected<void, std::string> {
         force = true;
         return {};
       }},
      {"print", false, "also print the public key",
       [&](const std::string&) -> std::expected<void, std::string> {
         print = true;
         return {};
       }},
  };
  auto pos = cli::parse_mixed(args, flags);
  if (!pos) {
    fmt::print(stderr, "pd-diag keygen: {}\n", pos.error());
    return 2;
  }
  if (pos->size() != 1) {
    fmt::print(stderr, "pd-diag keygen: expected one BASE (writes BASE.key and BASE.pub), got {}\n", pos->size());
    return 2;
  }
  const std::string& base = pos->front();
  // BASE names the files, BASE.key and BASE.pub: an empty name, or one ending in a folder,
  // would write hidden files ".key" and ".pub" that nobody finds.
  const std::string name = std::filesystem::path(base).filename().string();
  if (base.empty() || base.ends_with('/') || name == "." || name == "..") {
    fmt::print(stderr, "pd-diag keygen: BASE '{}' names no file: give a name, e.g. keys/remote (writes keys/remote.key "
               "and keys/remote.pub)\n", base);
    return 2;
  }
  const auto keys = link::generate_keypair();
  if (!keys) {
    fmt::print(stderr, "pd-diag keygen: {}\n", keys.error());
    return 1;
  }
  // A fresh clone has no keys/ folder: make it, private, rather than fail in it.
  const auto folder = std::filesystem::path(base).parent_path();
  auto made = make_key_folders(folder);
  if (!made) {
    fmt::print(stderr, "pd-diag keygen: {}\n", made.error());
    return 1;
  }
  for (const auto& f : *made) fmt::print(stderr, "pd-diag keygen: created the folder {} (mode 0700)\n", f);
  if (auto w = link::write_keypair(base, *keys, force); !w) {
    fmt::print(stderr, "pd-diag keygen: {}\n", w.error());
    return 1;
  }
  fmt::print(stderr, "pd-diag keygen: wrote {0}.key (secret, mode 0600) and {0}.pub\n", base);
  if (print) fmt::print("{}\n", keys->public_key);
  return 0;
}

}  // namespace pd::diag
