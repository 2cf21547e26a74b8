#include "auvsurvey/core/quantity_error.hpp"

#include <utility>

namespace auvsurvey {

QuantityError::QuantityError(std::string quantity, std::string rest)
    : UsageError(quantity + rest), quantity_(std::move(quantity)), rest_(std::move(rest)) {}

}  // namespace auvsurvey
