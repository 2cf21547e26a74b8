#pragma once
// GDAL's messages while the io layer calls it (private to lib/src/io).

#include <cpl_error.h>

#include <filesystem>
#include <string>
#include <vector>

#include "auvsurvey/core/warning.hpp"

namespace auvsurvey::io::detail {

// The library never prints: GDAL's messages are collected here instead of
// going to stderr, and the last error becomes the Error's text. Its warnings
// say the data changed on the way (libtiff ignoring a damaged GeoKey
// directory or tie point drops the georeferencing; GDAL calls GeoTIFF tags
// corrupt and ignores them): each becomes one of ours (core/warning.hpp),
// named after the file. GDAL names the file in some of them and not in
// others of the same cause, so its own name is taken off first.
class GdalErrors {
 public:
  explicit GdalErrors(std::string name = {}, std::string gdal_path = {})
      : name_(std::move(name)), gdal_path_(std::move(gdal_path)) {
    CPLPushErrorHandlerEx(&GdalErrors::handler, this);
    CPLErrorReset();
  }
  ~GdalErrors() { CPLPopErrorHandler(); }
  GdalErrors(const GdalErrors&) = delete;
  GdalErrors& operator=(const GdalErrors&) = delete;
  bool failed() const { return failed_; }
  // GDAL's errors in a call that went on and succeeded say what it dropped
  // (PROJ's "proj_create: crs not found" for a layer's CRS, which the
  // layer then lacks): where the caller keeps the result, each is a warning.
  void failures_as_warnings() {
    for (const std::string& f : failures_) warning(f);
    if (more_failures_ > 0) warning(std::to_string(more_failures_) + " more GDAL errors not shown");
    failures_.clear();
    more_failures_ = 0;
  }
  std::string last() const { return message_.empty() ? std::string("GDAL failed without a message") : message_; }

 private:
  static void CPL_STDCALL handler(CPLErr level, CPLErrorNum, const char* message) {
    auto* self = static_cast<GdalErrors*>(CPLGetErrorHandlerUserData());
    if (!self) return;
    if (level == CE_Warning && message) {
      self->warning(message);
      return;
    }
    if (level < CE_Failure) return;
    self->failed_ = true;
    self->message_ = message ? message : "";
    if (self->failures_.size() < 20)
      self->failures_.push_back(self->message_);
    else
      ++self->more_failures_;
  }
  void warning(std::string text) const {
    // Some drivers end their message with a newline.
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    for (const std::string& own : {gdal_path_, name_, std::filesystem::path(gdal_path_).filename().string()})
      if (!own.empty() && text.rfind(own + ": ", 0) == 0) {
        text = text.substr(own.size() + 2);
        break;
      }
    warn((name_.empty() ? std::string() : name_ + ": ") + text);
  }
  std::string name_, gdal_path_;
  bool failed_ = false;
  std::string message_;
  std::vector<std::string> failures_;
  std::size_t more_failures_ = 0;
};

}  // namespace auvsurvey::io::detail
