#pragma once
// Errors of a pipeline stage: a step (the Poisson solver, the reconstruction)
// that refuses the data it was handed does not know which file the data came
// from. It names itself; its caller names the file with in_file().

#include <string>

#include "auvsurvey/core/error.hpp"

namespace auvsurvey {

class StageError : public Error {
 public:
  // Reads "stage: message".
  StageError(std::string stage, const std::string& message);

  // The same error naming the file its data came from: "file: stage: message".
  StageError in_file(std::string file) const;

  const std::string& stage() const noexcept { return stage_; }
  // The message without the stage.
  const std::string& what_failed() const noexcept { return what_failed_; }

 private:
  StageError(std::string file, std::string stage, const std::string& message);

  std::string stage_;
  std::string what_failed_;
};

}  // namespace auvsurvey
