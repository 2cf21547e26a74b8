#include "auvsurvey/io/file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <streambuf>
#include <vector>

#include "auvsurvey/core/error.hpp"

namespace auvsurvey::io {
namespace {

std::string errno_text() { return std::strerror(errno); }

std::string read_fd(int fd, const std::string& name, std::uint64_t max_bytes) {
  std::string out;
  struct stat st {};
  if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode)) {
    if (static_cast<std::uint64_t>(st.st_size) > max_bytes)
      throw Error(name, "file is larger than the limit of " + std::to_string(max_bytes) + " bytes");
    out.reserve(static_cast<std::size_t>(st.st_size));
  } else if (fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) {
    throw Error(name, "is a directory");
  }
  std::vector<char> chunk(1 << 16);
  for (;;) {
    ssize_t n = ::read(fd, chunk.data(), chunk.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      throw Error(name, "read failed: " + errno_text());
    }
    if (n == 0) break;
    if (out.size() + static_cast<std::size_t>(n) > max_bytes)
      throw Error(name, "input is larger than the limit of " + std::to_string(max_bytes) + " bytes");
    out.append(chunk.data(), static_cast<std::size_t>(n));
  }
  return out;
}

// The names of the temporaries not yet renamed or removed, where a signal
// handler can reach them: a fixed table of atomic pointers (no allocation, no
// lock in the handler), used up to a high-water mark so that neither the
// handler nor a search reads the untouched rest (never resident). A run's
// finished outputs wait in their group until it ends (cam-sim: one a view),
// so the table holds a million; a run with more alive loses the clean-up of
// the excess only.
constexpr std::size_t kTrackedSlots = std::size_t{1} << 20;
std::atomic<char*> g_tracked[kTrackedSlots];
std::atomic<std::size_t> g_tracked_used{0};  // slots at and past it were never used

extern "C" void remove_temporaries_and_die(int sig) {
  const std::size_t used = std::min(g_tracked_used.load(), kTrackedSlots);
  for (std::size_t i = 0; i < used; ++i)
    if (char* name = g_tracked[i].load()) ::unlink(name);
  // Then the scratch folders, now that the files in them are gone (unlink
  // leaves a folder, rmdir a file).
  for (std::size_t i = 0; i < used; ++i)
    if (char* name = g_tracked[i].load()) ::rmdir(name);
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

void install_cleanup_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (int sig : {SIGTERM, SIGINT, SIGHUP}) {
      struct sigaction old {};
      // A signal the caller ignores or handles stays theirs.
      if (::sigaction(sig, nullptr, &old) != 0 || old.sa_handler != SIG_DFL) continue;
      struct sigaction sa {};
      sa.sa_handler = remove_temporaries_and_die;
      sigemptyset(&sa.sa_mask);
      ::sigaction(sig, &sa, nullptr);
    }
  });
}

// Guards the searches (not the handler): a slot freed below the mark is
// found again by the next track(), so the mark grows only with the most
// temporaries alive at once.
std::mutex g_track_mutex;

void track(const std::string& name) {
  install_cleanup_handlers();
  char* copy = ::strdup(name.c_str());
  if (!copy) return;
  std::lock_guard<std::mutex> lock(g_track_mutex);
  const std::size_t used = g_tracked_used.load();
  for (std::size_t i = 0; i < used; ++i) {
    char* empty = nullptr;
    if (g_tracked[i].compare_exchange_strong(empty, copy)) return;
  }
  if (used == kTrackedSlots) {
    std::free(copy);
    return;
  }
  g_tracked[used].store(copy);
  g_tracked_used.store(used + 1);
}

void untrack(const std::string& name) {
  std::lock_guard<std::mutex> lock(g_track_mutex);
  const std::size_t used = g_tracked_used.load();
  for (std::size_t i = used; i-- > 0;) {
    char* held = g_tracked[i].load();
    if (held && name == held && g_tracked[i].compare_exchange_strong(held, nullptr)) {
      std::free(held);
      return;
    }
  }
}

thread_local CommitGroup* t_group = nullptr;

// Devices, FIFOs and sockets cannot be replaced by a rename (and as root the
// rename would turn /dev/null into a regular file): they are written through.
bool write_through(const std::string& target) {
  struct stat st {};
  if (target.rfind("/dev/", 0) == 0 || target.rfind("/proc/", 0) == 0) return ::stat(target.c_str(), &st) == 0;
  return ::stat(target.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode);
}

}  // namespace

CommitGroup::CommitGroup() : outer_(t_group) { t_group = this; }

CommitNow::CommitNow() : saved_(t_group) { t_group = nullptr; }
CommitNow::~CommitNow() { t_group = saved_; }

CommitGroup::~CommitGroup() {
  for (const auto& p : pending_) {
    ::unlink(p.temporary.c_str());
    untrack(p.temporary);
  }
  if (t_group == this) t_group = outer_;
}

void CommitGroup::commit() {
  if (t_group == this) t_group = outer_;
  if (outer_) {
    outer_->pending_.insert(outer_->pending_.end(), pending_.begin(), pending_.end());
    pending_.clear();
    return;
  }
  // The renames run back to back, with nothing between them, so that a kill
  // finds the files all old or all new in all but a microseconds' window.
  std::size_t done = 0;
  int failed = 0;
  for (; done < pending_.size(); ++done)
    if (::rename(pending_[done].temporary.c_str(), pending_[done].target.c_str()) != 0) {
      failed = errno;
      break;
    }
  for (std::size_t k = 0; k < done; ++k) untrack(pending_[k].temporary);
  const std::string target = failed ? pending_[done].target : std::string();
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(done));
  if (failed) {
    errno = failed;
    throw Error(target, "cannot rename the finished output into place: " + errno_text());
  }
}

namespace {

// A descriptor opened for reading, closed however the read ends.
struct ReadFd {
  int fd;
  ReadFd(const std::string& path, int flags) : fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC | flags)) {
    if (fd < 0) throw Error(path, "cannot open: " + errno_text());
  }
  ~ReadFd() { ::close(fd); }
  ReadFd(const ReadFd&) = delete;
  ReadFd& operator=(const ReadFd&) = delete;
};

}  // namespace

std::string read_file(const std::string& path, std::uint64_t max_bytes) {
  if (path == "-") return read_fd(STDIN_FILENO, path, max_bytes);
  const ReadFd in(path, 0);
  return read_fd(in.fd, path, max_bytes);
}

std::string read_regular_file(const std::string& path, std::uint64_t max_bytes) {
  // O_NONBLOCK: opening a FIFO for reading would wait for a writer.
  const ReadFd in(path, O_NONBLOCK);
  struct stat st {};
  if (::fstat(in.fd, &st) != 0) throw Error(path, "cannot read its status: " + errno_text());
  if (!S_ISREG(st.st_mode))
    throw Error(path, "is not a regular file (a FIFO, a device or a folder); refusing to read it");
  const int flags = ::fcntl(in.fd, F_GETFL);
  if (flags >= 0) ::fcntl(in.fd, F_SETFL, flags & ~O_NONBLOCK);
  return read_fd(in.fd, path, max_bytes);
}

bool is_special_file(const std::string& path) {
  if (path.empty() || path == "-") return false;
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode);
}

// A stream buffer over a file descriptor whose every write is checked; the
// first failure is remembered and reported by commit().
class AtomicOutput::Buffer : public std::streambuf {
 public:
  explicit Buffer(int fd) : fd_(fd), storage_(1 << 16) {
    setp(storage_.data(), storage_.data() + storage_.size());
  }
  int fd() const { return fd_; }
  int failed_errno() const { return errno_; }
  bool drain() {
    const char* p = pbase();
    std::size_t left = static_cast<std::size_t>(pptr() - pbase());
    while (left > 0 && errno_ == 0) {
      ssize_t n = ::write(fd_, p, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        errno_ = errno;
        break;
      }
      p += n;
      left -= static_cast<std::size_t>(n);
    }
    setp(storage_.data(), storage_.data() + storage_.size());
    return errno_ == 0;
  }

 protected:
  int_type overflow(int_type ch) override {
    if (!drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(ch, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(ch);
      pbump(1);
    }
    return traits_type::not_eof(ch);
  }
  int sync() override { return drain() ? 0 : -1; }

 private:
  int fd_;
  std::vector<char> storage_;
  int errno_ = 0;
};

AtomicOutput::AtomicOutput(std::string target) : target_(std::move(target)) {
  int fd = STDOUT_FILENO;
  if (target_ != "-" && write_through(target_)) {
    fd = ::open(target_.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) throw Error(target_, "cannot open: " + errno_text());
    direct_ = true;
  } else if (target_ != "-") {
    std::filesystem::path p(target_);
    if (std::filesystem::is_directory(p)) throw Error(target_, "is a directory");
    std::string dir = p.parent_path().empty() ? std::string(".") : p.parent_path().string();
    std::string pattern = dir + "/." + p.filename().string() + ".tmp.XXXXXX";
    std::vector<char> name(pattern.begin(), pattern.end());
    name.push_back('\0');
    fd = ::mkstemp(name.data());
    if (fd < 0) throw Error(target_, "cannot create a temporary file beside it: " + errno_text());
    temporary_ = name.data();
    track(temporary_);
    // mkstemp makes the file 0600; give it the mode an ordinary create would,
    // or keep the mode of the file it replaces.
    struct stat st {};
    mode_t mode;
    if (::stat(target_.c_str(), &st) == 0) {
      mode = st.st_mode & 07777;
    } else {
      mode_t mask = ::umask(0);
      ::umask(mask);
      mode = 0666 & ~mask;
    }
    ::fchmod(fd, mode);
  }
  buffer_ = std::make_unique<Buffer>(fd);
  stream_ = std::make_unique<std::ostream>(buffer_.get());
}

AtomicOutput::~AtomicOutput() {
  if (!temporary_.empty() && !committed_) {
    ::close(buffer_->fd());
    ::unlink(temporary_.c_str());
    untrack(temporary_);
  }
  if (direct_ && !committed_) ::close(buffer_->fd());
}

std::ostream& AtomicOutput::stream() { return *stream_; }

void AtomicOutput::commit() {
  const std::string name = target_ == "-" ? std::string("<stdout>") : target_;
  stream_->flush();
  if (!buffer_->drain() || buffer_->failed_errno() != 0) {
    errno = buffer_->failed_errno();
    throw Error(name, "write failed: " + errno_text());
  }
  if (target_ == "-") {
    committed_ = true;
    return;
  }
  int fd = buffer_->fd();
  if (direct_) {
    committed_ = true;
    if (::close(fd) != 0) throw Error(name, "close failed: " + errno_text());
    return;
  }
  if (::fsync(fd) != 0 && errno != EINVAL) {
    throw Error(name, "write failed: " + errno_text());
  }
  committed_ = true;  // the descriptor is closed below whatever happens
  if (::close(fd) != 0) {
    int saved = errno;
    ::unlink(temporary_.c_str());
    untrack(temporary_);
    errno = saved;
    throw Error(name, "close failed: " + errno_text());
  }
  if (t_group) {
    t_group->pending_.push_back({temporary_, target_});
    return;
  }
  if (::rename(temporary_.c_str(), target_.c_str()) != 0) {
    int saved = errno;
    ::unlink(temporary_.c_str());
    untrack(temporary_);
    errno = saved;
    throw Error(name, "cannot rename the finished output into place: " + errno_text());
  }
  untrack(temporary_);
}

void write_file_atomically(const std::string& target, const std::string& bytes) {
  AtomicOutput out(target);
  out.stream().write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.commit();
}

bool same_file(const std::string& a, const std::string& b) {
  if (a == "-" || b == "-") return false;
  std::error_code ec;
  return std::filesystem::equivalent(a, b, ec) && !ec;
}

namespace {

// What a path names, for the run-path check: an existing regular file by its
// device and inode (so hard links and symbolic links agree), a file not made
// yet by its absolute, normalised name with its existing directories
// resolved; stdout as "-"; anything else (a device, a FIFO) as nothing.
struct Target {
  enum Kind { none, file, future, stdio } kind = none;
  dev_t dev = 0;
  ino_t ino = 0;
  std::string name;
};

Target target_of(const std::string& path) {
  Target t;
  if (path.empty()) return t;
  if (path == "-") {
    t.kind = Target::stdio;
    return t;
  }
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISREG(st.st_mode)) t.kind = Target::file, t.dev = st.st_dev, t.ino = st.st_ino;
    return t;
  }
  std::error_code ec;
  std::filesystem::path p = std::filesystem::weakly_canonical(std::filesystem::absolute(path, ec), ec);
  if (ec) p = std::filesystem::absolute(path, ec).lexically_normal();
  t.kind = Target::future;
  t.name = p.string();
  return t;
}

bool same_target(const Target& a, const Target& b) {
  if (a.kind == Target::none || a.kind != b.kind) return false;
  if (a.kind == Target::file) return a.dev == b.dev && a.ino == b.ino;
  return a.name == b.name;  // stdio: both "-"
}

}  // namespace

void refuse_output_over_input(const std::string& output, const std::string& input) {
  if (input == "-") return;
  if (same_target(target_of(output), target_of(input)))
    throw UsageError("output " + output + " is the input " + input + "; refusing to overwrite it");
}

void check_run_paths(const std::vector<NamedPath>& inputs, const std::vector<NamedPath>& outputs) {
  std::vector<Target> out;
  out.reserve(outputs.size());
  for (const auto& o : outputs) out.push_back(target_of(o.path));
  for (const auto& i : inputs) {
    if (i.path == "-") continue;
    const Target in = target_of(i.path);
    for (std::size_t k = 0; k < outputs.size(); ++k)
      if (outputs[k].option != i.option && same_target(out[k], in))
        throw UsageError(outputs[k].option + " " + outputs[k].path + " is the input " + i.option + " " + i.path +
                         "; refusing to overwrite it");
  }
  for (std::size_t a = 0; a < outputs.size(); ++a)
    for (std::size_t b = a + 1; b < outputs.size(); ++b)
      if (same_target(out[a], out[b]))
        throw UsageError(outputs[a].option + " " + outputs[a].path + " and " + outputs[b].option + " " +
                         outputs[b].path + " name the same file; each output needs its own");
}

std::string extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

std::string display_name(const std::string& path) {
  if (path == "-") return "stdin";
  const std::string name = std::filesystem::path(path).filename().string();
  return name.empty() ? path : name;
}

ScratchFolder::ScratchFolder(std::string path) : path_(std::move(path)) {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
  track(path_);
  std::filesystem::create_directories(path_, ec);
  if (ec) {
    untrack(path_);
    throw Error(path_, "cannot make the scratch folder: " + ec.message());
  }
}

ScratchFolder::~ScratchFolder() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
  for (const std::string& f : files_) untrack(f);
  untrack(path_);
}

std::string ScratchFolder::file(const std::string& name) {
  std::string f = path_ + "/" + name;
  track(f);
  files_.push_back(f);
  return f;
}

}  // namespace auvsurvey::io
