#include "auvsurvey/core/stage_error.hpp"

#include <utility>

namespace auvsurvey {

StageError::StageError(std::string stage, const std::string& message)
    : Error(stage + ": " + message), stage_(std::move(stage)), what_failed_(message) {}

StageError::StageError(std::string file, std::string stage, const std::string& message)
    : Error(std::move(file), stage + ": " + message), stage_(std::move(stage)), what_failed_(message) {}

StageError StageError::in_file(std::string file) const { return StageError(std::move(file), stage_, what_failed_); }

}  // namespace auvsurvey
