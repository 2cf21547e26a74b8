#pragma once
// Reading whole inputs and writing outputs atomically.
//
// Every output goes to a temporary file beside its target and is renamed into
// place only once every write, the flush and the close have succeeded, so a
// failed or killed run leaves whatever the user had untouched. "-" names the
// standard input or output. Temporaries still open when the process gets
// SIGTERM, SIGINT or SIGHUP are removed before it dies.

#include <cstdint>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

namespace auvsurvey::io {

// Inputs larger than this are refused rather than read into memory.
inline constexpr std::uint64_t kDefaultMaxInputBytes = std::uint64_t{8} << 30;  // 8 GiB

// The whole content of a file ("-": the standard input). Throws Error.
std::string read_file(const std::string& path, std::uint64_t max_bytes = kDefaultMaxInputBytes);

// The whole content of a file kept beside the data (a cache, a sidecar),
// which must be a regular file: it is opened without blocking and refused
// when it is anything else, so that a FIFO in its place is not waited on
// forever and a device (a link to /dev/zero) is not read without end.
// Throws Error.
std::string read_regular_file(const std::string& path, std::uint64_t max_bytes);

// True when `path` exists and is neither a regular file nor a folder (a FIFO,
// a device, a socket).
bool is_special_file(const std::string& path);

class AtomicOutput {
 public:
  // Creates the temporary file beside `target` ("-": writes to stdout instead).
  explicit AtomicOutput(std::string target);
  ~AtomicOutput();  // removes the temporary file unless commit() succeeded
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  std::ostream& stream();
  // Flushes, syncs, closes and renames into place; throws Error on any failure.
  void commit();
  const std::string& target() const { return target_; }
  // The temporary file beside the target ("" for stdout or a device): a
  // writer that must open the file itself by name (GDAL) writes into it, and
  // writes nothing to stream(); commit() then syncs and renames it.
  const std::string& temporary() const { return temporary_; }

 private:
  class Buffer;
  std::string target_;
  std::string temporary_;
  std::unique_ptr<Buffer> buffer_;
  std::unique_ptr<std::ostream> stream_;
  bool committed_ = false;
  bool direct_ = false;  // writing straight into a device or FIFO
};

// Makes the outputs of a run all-or-nothing. While a group is alive on this
// thread, AtomicOutput::commit() writes, syncs and closes its temporary file
// but leaves the rename to the group's commit(), which renames them all at the
// end; a group destroyed without commit() removes every temporary it holds, so
// a run that fails on its third file keeps the user's first two. Groups nest:
// only the outermost one renames. A target that is not a regular file (a
// device, a FIFO) is written through at once, as there is nothing to rename.
class CommitGroup {
 public:
  CommitGroup();
  ~CommitGroup();
  CommitGroup(const CommitGroup&) = delete;
  CommitGroup& operator=(const CommitGroup&) = delete;
  // Renames every finished temporary into place, in the order they finished.
  void commit();

 private:
  friend class AtomicOutput;
  struct Pending {
    std::string temporary, target;
  };
  CommitGroup* outer_ = nullptr;
  std::vector<Pending> pending_;
};

// Outputs a run writes progressively (survey's log, rewritten after every row)
// must survive an interrupted run up to their last update, so they cannot wait
// for the group: while one of these is alive on the thread, commits rename at
// once, each still atomic on its own.
class CommitNow {
 public:
  CommitNow();
  ~CommitNow();
  CommitNow(const CommitNow&) = delete;
  CommitNow& operator=(const CommitNow&) = delete;

 private:
  CommitGroup* saved_;
};

// A fresh scratch folder (a spill of sorted records, gigabytes on a survey
// of a square kilometre) removed with everything in it when the object goes,
// and, like the temporaries above, when the process gets SIGTERM, SIGINT or
// SIGHUP: the files made through file() are unlinked, then the folder
// removed. Throws Error when the folder cannot be made.
class ScratchFolder {
 public:
  explicit ScratchFolder(std::string path);
  ~ScratchFolder();
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  const std::string& path() const { return path_; }
  // path()/name, removed on a signal from now on (call it before making the file).
  std::string file(const std::string& name);

 private:
  std::string path_;
  std::vector<std::string> files_;
};

// Convenience: write `bytes` to `target` atomically.
void write_file_atomically(const std::string& target, const std::string& bytes);

// True when both paths name the same existing file (hard links and ./ included).
bool same_file(const std::string& a, const std::string& b);

// Throws UsageError when the output would overwrite one of the inputs.
void refuse_output_over_input(const std::string& output, const std::string& input);

// A path a run names, with the option that names it (for the message).
struct NamedPath {
  std::string option;  // "--log", "input", ...
  std::string path;
};
// The one check of a run's paths, made before anything is written: no output
// names an input, and no two outputs name one file, whatever the spelling
// (./, .., symbolic and hard links) and whether or not the file exists yet.
// An option found in both lists (a cache read and written back) is not
// compared with itself. Empty paths are skipped; "-" is never an input's
// file, and only one output may go to stdout; existing files that are not
// regular (a device, a FIFO) are skipped, as nothing replaces them. Throws
// UsageError naming both options.
void check_run_paths(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs);

// Lower-cased extension of a path, without the dot ("" when none).
std::string extension(const std::string& path);

// A file's name for titles and legends: its last component ("-": "stdin").
std::string display_name(const std::string& path);

}  // namespace auvsurvey::io
