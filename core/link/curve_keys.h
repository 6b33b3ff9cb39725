#pragma once
// CURVE key pairs for the link (ZeroMQ's CurveZMQ: Curve25519, keys written in Z85, 40
// characters). A site's key file holds both keys and is readable by its owner only; the
// public half goes in a .pub file that is handed to the other site.
#include <expected>
#include <string>
#include <string_view>
#include <vector>

namespace pd::link {

struct CurveKeyPair {
  std::string public_key;   // Z85
  std::string secret_key;   // Z85
};

bool is_z85_key(std::string_view key);
std::expected<CurveKeyPair, std::string> generate_keypair();
// Writes BASE.key (both keys, mode 0600) and BASE.pub; refuses to overwrite either unless
// `overwrite` (a lost secret key locks the operator out).
std::expected<void, std::string> write_keypair(const std::string& base, const CurveKeyPair& keys, bool overwrite);
// A .key file (both keys present, and the public key is the secret key's).
std::expected<CurveKeyPair, std::string> read_keypair(const std::string& path);
// Public keys from a .pub file, a .key file or a list: one per line, either
// "public-key = KEY" or "KEY [label]"; a line starting with '#' is a comment. At least one key.
std::expected<std::vector<std::string>, std::string> read_public_keys(const std::string& path);

}  // namespace pd::link
