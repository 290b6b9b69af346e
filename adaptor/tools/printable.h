// Text from a file as a message may show it: control characters as \xNN, so that a file cannot
// set the terminal's title or clear its screen through the messages that quote it.
#pragma once

#include <string>
#include <string_view>

namespace osao {

inline std::string printable(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    const unsigned char byte = static_cast<unsigned char>(c);
    if (byte < 32 || byte == 127) {
      static const char hex[] = "0123456789abcdef";
      out += "\\x", out += hex[byte >> 4], out += hex[byte & 15];
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace osao
