#pragma once
// Usage errors in the library's words. A library function knows the
// quantity a value is (the budget, the tile margin), not the option a tool
// read it from, so it names the quantity: what() is the quantity's words and
// the rest of the message ("budget must be a path length from 0 to 1e6 m").
// A tool writes the option it takes that quantity from instead
// (cli::Tool::run: "--budget must be ..."), so a library caller and a
// command-line user each read their own names.

#include <string>

#include "auvsurvey/core/error.hpp"

namespace auvsurvey {

class QuantityError : public UsageError {
 public:
  // `rest` follows the quantity: " must be positive", ": 'x' is not one of ...".
  QuantityError(std::string quantity, std::string rest);

  const std::string& quantity() const noexcept { return quantity_; }
  const std::string& rest() const noexcept { return rest_; }

 private:
  std::string quantity_, rest_;
};

}  // namespace auvsurvey
