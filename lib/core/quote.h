// Text from outside (option names, file names, device specs, user-given names) in an error message:
// in single quotes, control characters escaped and long text shortened, so that every message stays
// one readable line whatever the caller passed.
#pragma once
#include <cstdio>
#include <string>

namespace vrc {

// At most kMaxQuoted characters are shown, then "...".
constexpr size_t kMaxQuoted = 512;

inline std::string squote(const std::string& text) {
  std::string out = "'";
  size_t shown = 0;
  for (char ch : text) {
    if (shown == kMaxQuoted) {
      out += "...";
      break;
    }
    const auto c = static_cast<unsigned char>(ch);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += ch;
    }
    ++shown;
  }
  out += "'";
  return out;
}

}  // namespace vrc
