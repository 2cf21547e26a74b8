#pragma once
// The CSV parser as it was before CsvTable put its fields into one buffer,
// as the reference that the unit tests compare CsvTable::parse with on random
// text, and that tests/bench/bench_csv.cpp times it against.
#include <string>
#include <string_view>
#include <vector>

#include "auvsurvey/core/error.hpp"

namespace auvsurvey::test_support {

// A string a field, a vector a row. CsvTable::parse must equal it on every
// input, quotes, blanks, CR, NUL and ragged rows included.
struct ReferenceCsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<long> lines;
};

inline std::string_view reference_trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

inline ReferenceCsvTable reference_csv_parse(const std::string& text, const std::string& name) {
  ReferenceCsvTable table;
  std::vector<std::string> row;
  std::string field;
  long line = 1, row_line = 1;
  bool in_quotes = false, field_quoted = false, header_done = false;
  auto finish_row = [&]() {
    row.push_back(field_quoted ? field : std::string(reference_trim(field)));
    field.clear();
    field_quoted = false;
    if (row.size() == 1 && row[0].empty()) {
      row.clear();
      return;
    }
    if (!header_done) {
      for (const auto& h : row)
        if (h.empty()) throw Error(name, row_line, "empty column name in the header");
      table.header = std::move(row);
      header_done = true;
    } else {
      if (row.size() != table.header.size())
        throw Error(name, row_line,
                    "row has " + std::to_string(row.size()) + " fields, the header has " +
                        std::to_string(table.header.size()));
      table.rows.push_back(std::move(row));
      table.lines.push_back(row_line);
    }
    row.clear();
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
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
    if (c == '"' && reference_trim(field).empty()) {
      in_quotes = true;
      field_quoted = true;
      field.clear();
    } else if (c == ',') {
      row.push_back(field_quoted ? field : std::string(reference_trim(field)));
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


}  // namespace auvsurvey::test_support
