#include "auvsurvey/core/format.hpp"

#include <cmath>
#include <cstdio>
#include <string>

namespace auvsurvey {

std::string human_number(double value, int significant) {
  char text[64];
  const double magnitude = std::abs(value);
  if (std::isfinite(value) && magnitude >= 1.0 && magnitude < 1e15) {
    // Whole metres and more: every integer digit (an offset of 8700002.5 m
    // must not read 8.7e+06), and three decimals at most.
    std::snprintf(text, sizeof text, "%.3f", value);
    std::string s = text;
    s.erase(s.find_last_not_of('0') + 1);
    if (s.back() == '.') s.pop_back();
    return s;
  }
  std::snprintf(text, sizeof text, "%.*g", significant, value);
  return text;
}

std::string printable(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  auto hex = [&](unsigned char c) {
    static const char* digits = "0123456789abcdef";
    out += "\\x";
    out += digits[c >> 4];
    out += digits[c & 15];
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (c == '\t') out += "\\t";
    else if (c < 0x20 || c == 0x7f) hex(c);
    else if (c == 0xc2 && i + 1 < text.size() && static_cast<unsigned char>(text[i + 1]) >= 0x80 &&
             static_cast<unsigned char>(text[i + 1]) <= 0x9f) {
      hex(c);  // U+0080..U+009F: the C1 controls (CSI is U+009B)
      hex(static_cast<unsigned char>(text[++i]));
    } else out += static_cast<char>(c);
  }
  return out;
}

}  // namespace auvsurvey
