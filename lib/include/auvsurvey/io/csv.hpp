#pragma once
// CSV as every tool reads and writes it: one header row of snake_case names,
// '.' as the decimal point whatever the locale, numbers that round-trip, an
// empty field for a missing value. Columns are found by name, so extra columns
// and any column order are accepted.

#include <cstddef>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace auvsurvey::io {

// Locale-independent number parsing; nullopt when `text` is not one whole number.
std::optional<double> parse_double(std::string_view text);
std::optional<long long> parse_integer(std::string_view text);

// Shortest text that reads back as the same double ("nan"/"inf" are never
// written: callers write an empty field for a missing value). For what tools
// read back as input: paths, poses, clouds, meshes, maps and their frames.
std::string format_double(double value);

// Results (logs, summaries, metrics tables): the shortest text of at most 15
// significant digits, the most every double keeps, so that arithmetic's last
// bit does not print as 70.00000000000001 or 2.6275999999999997 (70, 2.6276).
// The text reads back as the double nearest it, which prints as the same text.
std::string format_short(double value);

// How a CsvWriter prints its doubles.
enum class Digits { exact, short15 };  // format_double, format_short

class CsvTable {
 public:
  // Parses `text` (the whole file); `name` is used in error messages.
  // Throws Error with the line number on a ragged row or an unterminated quote.
  static CsvTable parse(const std::string& text, const std::string& name);
  static CsvTable read(const std::string& path);

  const std::vector<std::string>& header() const { return header_; }
  std::size_t rows() const { return lines_.size(); }
  const std::string& name() const { return name_; }

  // Index of a column; throws Error naming the file and the missing column.
  std::size_t column(const std::string& column_name) const;
  std::optional<std::size_t> find_column(const std::string& column_name) const;

  // The field's text, valid while the table lives; std::out_of_range past the table.
  std::string_view field(std::size_t row, std::size_t column) const;
  // The file line a data row came from, for messages.
  long line_of(std::size_t row) const { return lines_[row]; }

  // A finite number; throws Error "file:line: column c: ..." when the field is
  // empty, not a number, or not finite.
  double number(std::size_t row, std::size_t column) const;
  // nullopt for an empty field; throws as number() otherwise.
  std::optional<double> optional_number(std::size_t row, std::size_t column) const;
  long long integer(std::size_t row, std::size_t column) const;
  // Throws as number() for the first field of these columns (those the table
  // has) that is not empty and not a finite number: a reader that uses only
  // some columns of a known format still refuses nan and inf in the others.
  void check_finite(const std::vector<std::string>& columns) const;

 private:
  std::string name_;
  std::vector<std::string> header_;
  // Every data row's fields, row-major, one after another; ends_[k] is
  // where field k ends (field k starts where k - 1 ends).
  std::string cells_;
  std::vector<std::size_t> ends_;
  std::vector<long> lines_;
};

class CsvWriter {
 public:
  CsvWriter(std::ostream& out, const std::vector<std::string>& header, Digits digits = Digits::exact);
  CsvWriter& operator<<(double value);            // empty field when not finite
  CsvWriter& operator<<(long long value);
  CsvWriter& operator<<(int value) { return *this << static_cast<long long>(value); }
  CsvWriter& operator<<(std::size_t value) { return *this << static_cast<long long>(value); }
  CsvWriter& operator<<(const std::string& value);  // quoted when it needs to be
  CsvWriter& operator<<(const char* value) { return *this << std::string(value); }
  CsvWriter& empty();                              // a missing value
  void end_row();                                  // checks the row has every column

 private:
  void separator();
  std::ostream& out_;
  std::size_t columns_;
  std::size_t in_row_ = 0;
  Digits digits_ = Digits::exact;
};

}  // namespace auvsurvey::io
