#pragma once
// Numbers in messages for people: every integer digit and three decimals at
// most from 1 up ("620.206", "8700002.5"), six significant digits below 1 and
// from 1e15 ("0.0123457", "1e+308", "nan"); data files keep every digit
// (io::format_double).

#include <string>

namespace auvsurvey {

std::string human_number(double value, int significant = 6);

}  // namespace auvsurvey
