#pragma once
// A file holding one payload behind an 8-byte magic, a format version, the payload's length
// and its CRC-32. Written durably: a temporary file, fsync, rename, then an fsync of the
// folder, so after a crash at any moment the file is either the old one or the new one, whole.
// Read back only whole and intact: the header first (a file of another kind or version is not
// read further), then the length against the file's size, then the CRC.
#include <array>
#include <cstdint>
#include <expected>
#include <string>
#include <vector>

namespace pd::store {

using Magic = std::array<char, 8>;

std::expected<void, std::string> write_checked_file(const std::string& path, const Magic& magic, uint32_t version,
                                                    const std::vector<uint8_t>& payload);
// `what` names the kind of file in errors ("PD map").
std::expected<std::vector<uint8_t>, std::string> read_checked_file(const std::string& path, const Magic& magic,
                                                                   uint32_t version, const char* what);
// Any version from `oldest` to `newest`; the one read goes to *version_read.
std::expected<std::vector<uint8_t>, std::string> read_checked_file(const std::string& path, const Magic& magic,
                                                                   uint32_t oldest, uint32_t newest, const char* what,
                                                                   uint32_t* version_read);
// The same durability for a folder's entries: after a rename or an unlink in it.
std::expected<void, std::string> sync_folder(const std::string& dir);

}  // namespace pd::store
