#include "auvsurvey/io/csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/file.hpp"

namespace auvsurvey::io {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

}  // namespace

std::optional<double> parse_double(std::string_view text) {
  text = trim(text);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return std::nullopt;
  double value = 0.0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec == std::errc::result_out_of_range) {
    // from_chars reports underflow to a subnormal or zero as out of range too.
    return std::nullopt;
  }
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

std::optional<long long> parse_integer(std::string_view text) {
  text = trim(text);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return std::nullopt;
  long long value = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

std::string format_double(double value) {
  // Shortest round-trip text; fixed notation over the range people read
  // easily (so 500000 rather than 5e+05), scientific outside it.
  char buf[400];
  const double magnitude = std::fabs(value);
  const bool fixed = value == 0.0 || (magnitude >= 1e-5 && magnitude < 1e15);
  auto [end, ec] = fixed ? std::to_chars(buf, buf + sizeof buf, value, std::chars_format::fixed)
                         : std::to_chars(buf, buf + sizeof buf, value);
  if (ec != std::errc()) return std::string();
  return std::string(buf, end);
}

std::string format_short(double value) {
  if (!std::isfinite(value)) return format_double(value);
  // 15 significant digits, then the shortest text of the double nearest them.
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value, std::chars_format::general, 15);
  if (ec != std::errc()) return format_double(value);
  double rounded = value;
  std::from_chars(buf, end, rounded);
  return format_double(rounded);
}

CsvTable CsvTable::read(const std::string& path) { return parse(read_file(path), path); }

CsvTable CsvTable::parse(const std::string& text, const std::string& name) {
  // The fields go straight into one buffer (cells_, with their ends): a
  // string a field and a vector a row made a soundings table's parse mostly
  // malloc (a 200 MB table, 1.6 M rows of 9 fields).
  CsvTable table;
  table.name_ = name;
  std::string& cells = table.cells_;
  std::vector<std::size_t>& ends = table.ends_;
  std::size_t row_first = 0;    // the row's first field in ends
  std::size_t field_start = 0;  // the field's first byte in cells
  long line = 1;
  long row_line = 1;
  bool in_quotes = false;
  bool field_quoted = false;
  bool header_done = false;

  const auto row_begin = [&]() { return row_first == 0 ? std::size_t{0} : ends[row_first - 1]; };
  // An unquoted field is trimmed of blanks; a quoted one is kept as it is.
  const auto finish_field = [&]() {
    if (!field_quoted) {
      const std::string_view whole(cells.data() + field_start, cells.size() - field_start);
      const std::string_view kept = trim(whole);
      if (kept.size() != whole.size()) {
        const auto offset = static_cast<std::size_t>(kept.data() - cells.data());
        cells.erase(cells.begin() + static_cast<std::ptrdiff_t>(offset + kept.size()), cells.end());
        cells.erase(cells.begin() + static_cast<std::ptrdiff_t>(field_start),
                    cells.begin() + static_cast<std::ptrdiff_t>(offset));
      }
    }
    ends.push_back(cells.size());
    field_start = cells.size();
    field_quoted = false;
  };
  const auto finish_row = [&]() {
    finish_field();
    const std::size_t fields = ends.size() - row_first;
    const std::size_t begin = row_begin();
    const auto drop_row = [&]() {
      cells.resize(begin);
      ends.resize(row_first);
      field_start = begin;
    };
    if (fields == 1 && ends.back() == begin) {  // a blank line
      drop_row();
      return;
    }
    if (!header_done) {
      std::size_t from = begin;
      for (std::size_t k = row_first; k < ends.size(); ++k) {
        if (ends[k] == from) throw Error(name, row_line, "empty column name in the header");
        table.header_.emplace_back(cells, from, ends[k] - from);
        from = ends[k];
      }
      drop_row();
      header_done = true;
      return;
    }
    if (fields != table.header_.size())
      throw Error(name, row_line,
                  "row has " + std::to_string(fields) + " fields, the header has " +
                      std::to_string(table.header_.size()));
    table.lines_.push_back(row_line);
    row_first = ends.size();
  };
  // Whether the field so far is blanks only: there a quote opens a quoted field.
  const auto field_blank = [&]() {
    for (std::size_t k = field_start; k < cells.size(); ++k)
      if (cells[k] != ' ' && cells[k] != '\t' && cells[k] != '\r') return false;
    return true;
  };

  const char* const data = text.data();
  const std::size_t size = text.size();
  // Room for every field at once: a field is never longer than its text, and
  // fields are at most one more than the commas and line ends.
  cells.reserve(size);
  ends.reserve(static_cast<std::size_t>(std::count(text.begin(), text.end(), ',') +
                                         std::count(text.begin(), text.end(), '\n')) + 1);
  std::size_t i = 0;
  while (i < size) {
    // A run of ordinary bytes at once, up to the next byte that means something.
    std::size_t run = i;
    if (in_quotes)
      while (run < size && data[run] != '"' && data[run] != '\n' && data[run] != '\0') ++run;
    else
      while (run < size && data[run] != ',' && data[run] != '\n' && data[run] != '"' && data[run] != '\0') ++run;
    cells.append(data + i, run - i);
    i = run;
    if (i == size) break;
    const char c = data[i];
    if (c == '\0') throw Error(name, line, "binary data (a NUL byte) in a text file");
    if (in_quotes) {
      if (c == '"') {
        if (i + 1 < size && data[i + 1] == '"') {
          cells += '"';
          ++i;
        } else {
          in_quotes = false;
        }
      } else {  // a newline inside quotes is the field's
        ++line;
        cells += c;
      }
    } else if (c == '"') {
      if (field_blank()) {
        in_quotes = true;
        field_quoted = true;
        cells.resize(field_start);
      } else {
        cells += c;
      }
    } else if (c == ',') {
      finish_field();
    } else {  // '\n'
      finish_row();
      ++line;
      row_line = line;
    }
    ++i;
  }
  if (in_quotes) throw Error(name, row_line, "unterminated quoted field");
  if (cells.size() > field_start || ends.size() > row_first) finish_row();
  if (!header_done) throw Error(name, "empty CSV file: no header row");
  return table;
}

std::optional<std::size_t> CsvTable::find_column(const std::string& column_name) const {
  for (std::size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == column_name) return i;
  return std::nullopt;
}

std::size_t CsvTable::column(const std::string& column_name) const {
  auto index = find_column(column_name);
  if (!index) throw Error(name_, 1, "missing column '" + column_name + "' in the header");
  return *index;
}

std::string_view CsvTable::field(std::size_t row, std::size_t column) const {
  if (row >= rows() || column >= header_.size()) throw std::out_of_range("CsvTable::field: no such field");
  const std::size_t k = row * header_.size() + column;
  const std::size_t begin = k == 0 ? 0 : ends_[k - 1];
  return std::string_view(cells_.data() + begin, ends_[k] - begin);
}

std::optional<double> CsvTable::optional_number(std::size_t row, std::size_t column) const {
  const std::string_view text = field(row, column);
  if (text.empty()) return std::nullopt;
  auto value = parse_double(text);
  if (!value)
    throw Error(name_, lines_[row], "column " + header_[column] + ": '" + std::string(text) + "' is not a number");
  if (!std::isfinite(*value))
    throw Error(name_, lines_[row], "column " + header_[column] + ": value is not finite");
  return value;
}

void CsvTable::check_finite(const std::vector<std::string>& columns) const {
  for (const auto& c : columns)
    if (auto index = find_column(c))
      for (std::size_t r = 0; r < rows(); ++r) optional_number(r, *index);
}

double CsvTable::number(std::size_t row, std::size_t column) const {
  auto value = optional_number(row, column);
  if (!value) throw Error(name_, lines_[row], "column " + header_[column] + ": empty field");
  return *value;
}

long long CsvTable::integer(std::size_t row, std::size_t column) const {
  const std::string_view text = field(row, column);
  auto value = parse_integer(text);
  if (!value)
    throw Error(name_, lines_[row], "column " + header_[column] + ": '" + std::string(text) + "' is not an integer");
  return *value;
}

CsvWriter::CsvWriter(std::ostream& out, const std::vector<std::string>& header, Digits digits)
    : out_(out), columns_(header.size()), digits_(digits) {
  for (std::size_t i = 0; i < header.size(); ++i) out_ << (i ? "," : "") << header[i];
  out_ << '\n';
}

void CsvWriter::separator() {
  if (in_row_ >= columns_) throw Error("CSV row has more fields than the header");
  if (in_row_ > 0) out_ << ',';
  ++in_row_;
}

CsvWriter& CsvWriter::operator<<(double value) {
  separator();
  if (std::isfinite(value)) out_ << (digits_ == Digits::short15 ? format_short(value) : format_double(value));
  return *this;
}

CsvWriter& CsvWriter::operator<<(long long value) {
  separator();
  out_ << value;
  return *this;
}

CsvWriter& CsvWriter::operator<<(const std::string& value) {
  separator();
  if (value.find_first_of(",\"\n\r") == std::string::npos) {
    out_ << value;
  } else {
    out_ << '"';
    for (char c : value) out_ << (c == '"' ? std::string("\"\"") : std::string(1, c));
    out_ << '"';
  }
  return *this;
}

CsvWriter& CsvWriter::empty() {
  separator();
  return *this;
}

void CsvWriter::end_row() {
  if (in_row_ != columns_) throw Error("CSV row has fewer fields than the header");
  out_ << '\n';
  in_row_ = 0;
}

}  // namespace auvsurvey::io
