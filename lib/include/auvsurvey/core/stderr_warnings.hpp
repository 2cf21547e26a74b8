#pragma once
// What a library prints on stderr, turned into warnings (core/warning.hpp).
//
// Some libraries print on their own and offer no hook to take their messages:
// PCL 1.13's console (PCL_WARN, PCL_ERROR) and the Poisson code it bundles
// (fprintf to stderr), libjpeg and libpng under OpenCV 4.6 (whose logger has
// no replaceable sink before 4.8; it writes warnings to std::cerr). Their
// messages say an input changed on the way ("Corrupt JPEG data: premature end
// of data segment": the rest of the image is grey; "Leaf size is too small":
// the cloud was not downsampled), so they must reach the user as ours do.
//
// For its scope a StderrWarnings points the process's stderr descriptor at an
// unnamed in-memory file (memfd: nothing is left behind on a signal, and a
// writer never blocks, as it could on a full pipe); at the end of the scope
// each line written there becomes warn(prefix + line). It is process-wide:
// scopes on several threads take turns, and a line that this program's own
// code writes meanwhile on another thread ("tool: ...") goes back to stderr
// unchanged. A scope inside another on the same thread adds nothing (the
// outer one forwards). Where no memfd can be made, stderr is left as it is.

#include <cstddef>
#include <string>

namespace auvsurvey {

class StderrWarnings {
 public:
  explicit StderrWarnings(std::string prefix);
  ~StderrWarnings();
  // Ends the scope early and returns what was printed (at most 64 kB)
  // instead of forwarding it: for a call that failed, whose message then
  // belongs in the error (forward_text_as_warnings forwards it otherwise).
  std::string finish();
  StderrWarnings(const StderrWarnings&) = delete;
  StderrWarnings& operator=(const StderrWarnings&) = delete;

 private:
  std::string prefix_;
  int capture_ = -1;
  int saved_ = -1;
  bool owner_ = false;
};

// The most lines one scope (or one call below) forwards; the rest are counted
// in one more warning, so a library that prints a line per point cannot
// flood the terminal.
inline constexpr std::size_t kMaxForwardedLines = 20;

// Forwards the lines the descriptor `fd` holds from its start (a memfd or
// file another process wrote, e.g. a worker's stderr) as warnings, as a
// StderrWarnings scope does with its own; `fd` stays open.
void forward_lines_as_warnings(int fd, const std::string& prefix);

// The same for text taken with StderrWarnings::finish.
void forward_text_as_warnings(const std::string& text, const std::string& prefix);

// An unnamed in-memory file for such output (close-on-exec), or -1.
int make_capture_fd();

}  // namespace auvsurvey
