#include "auvsurvey/core/format.hpp"

#include <cstdio>

namespace auvsurvey {

std::string human_number(double value, int significant) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*g", significant, value);
  return text;
}

}  // namespace auvsurvey
