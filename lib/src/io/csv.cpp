#include "auvsurvey/io/csv.hpp"

#include <charconv>
#include <cmath>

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
  CsvTable table;
  table.name_ = name;
  std::vector<std::string> row;
  std::string field;
  long line = 1;
  long row_line = 1;
  bool in_quotes = false;
  bool field_quoted = false;
  bool header_done = false;

  auto finish_row = [&]() {
    row.push_back(field_quoted ? field : std::string(trim(field)));
    field.clear();
    field_quoted = false;
    bool blank = row.size() == 1 && row[0].empty();
    if (blank) {
      row.clear();
      return;
    }
    if (!header_done) {
      for (const auto& h : row)
        if (h.empty()) throw Error(name, row_line, "empty column name in the header");
      table.header_ = std::move(row);
      header_done = true;
    } else {
      if (row.size() != table.header_.size())
        throw Error(name, row_line,
                    "row has " + std::to_string(row.size()) + " fields, the header has " +
                        std::to_string(table.header_.size()));
      table.rows_.push_back(std::move(row));
      table.lines_.push_back(row_line);
    }
    row.clear();
  };

  for (std::size_t i = 0; i < text.size(); ++i) {
    char c = text[i];
    if (c == '\0') throw Error(name, line, "binary data (a NUL byte) in a text file");
    if (in_quotes) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') {
          field += '"';
          ++i;
        } else {
          in_quotes = false;
        }
      } else {
        if (c == '\n') ++line;
        field += c;
      }
      continue;
    }
    if (c == '"' && trim(field).empty()) {
      in_quotes = true;
      field_quoted = true;
      field.clear();
    } else if (c == ',') {
      row.push_back(field_quoted ? field : std::string(trim(field)));
      field.clear();
      field_quoted = false;
    } else if (c == '\n') {
      finish_row();
      ++line;
      row_line = line;
    } else {
      field += c;
    }
  }
  if (in_quotes) throw Error(name, row_line, "unterminated quoted field");
  if (!field.empty() || !row.empty()) finish_row();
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

const std::string& CsvTable::field(std::size_t row, std::size_t column) const {
  return rows_.at(row).at(column);
}

std::optional<double> CsvTable::optional_number(std::size_t row, std::size_t column) const {
  const std::string& text = field(row, column);
  if (text.empty()) return std::nullopt;
  auto value = parse_double(text);
  if (!value)
    throw Error(name_, lines_[row], "column " + header_[column] + ": '" + text + "' is not a number");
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
  const std::string& text = field(row, column);
  auto value = parse_integer(text);
  if (!value)
    throw Error(name_, lines_[row], "column " + header_[column] + ": '" + text + "' is not an integer");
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
