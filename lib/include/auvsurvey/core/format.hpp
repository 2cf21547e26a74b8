#pragma once
// Numbers in messages for people: every integer digit and three decimals at
// most from 1 up ("620.206", "8700002.5"), six significant digits below 1 and
// from 1e15 ("0.0123457", "1e+308", "nan"); data files keep every digit
// (io::format_double).

#include <string>

namespace auvsurvey {

std::string human_number(double value, int significant = 6);

// `text` safe to print on a terminal: control characters (C0, DEL, and C1 as
// UTF-8 encodes them), which a damaged or hostile input could carry into a
// message to move the cursor, recolour or retitle the terminal, become \xNN
// (\n, \r and \t as themselves: a message is one line); a backslash stays.
std::string printable(const std::string& text);

}  // namespace auvsurvey
