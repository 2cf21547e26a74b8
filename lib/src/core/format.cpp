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

}  // namespace auvsurvey
