#pragma once
// Numbers in messages for people: six significant digits ("620.206", "1e+308",
// "nan"), where data files keep every digit (io::format_double).

#include <string>

namespace auvsurvey {

std::string human_number(double value, int significant = 6);

}  // namespace auvsurvey
