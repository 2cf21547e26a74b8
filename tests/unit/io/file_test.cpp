#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <fstream>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/file.hpp"
#include "../scratch_dir.hpp"

using namespace auvsurvey;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) {
  return test_support::process_scratch_dir("auvsurvey-file-test-") / name;
}
std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
std::size_t entries(const fs::path& dir) {
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}
// Runs `body` in a forked child, which it ends by signalling itself while
// its objects still live (signal_self), and checks that the child died of
// `sig` (a body that returns exits 0, and fails the check).
void signal_self(int sig) { ::kill(::getpid(), sig); }
void die_by_signal(int sig, const std::function<void()>& body) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    body();
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), sig);
}
}  // namespace

TEST(AtomicOutput, ReplacesTheTargetOnlyOnCommit) {
  const fs::path target = scratch("out.txt");
  io::write_file_atomically(target.string(), "old");
  {
    io::AtomicOutput out(target.string());
    out.stream() << "new content";
    EXPECT_EQ(slurp(target), "old");  // not yet
    out.commit();
  }
  EXPECT_EQ(slurp(target), "new content");
}

TEST(AtomicOutput, AbandonedOutputLeavesTheOldFileAndNoTemporary) {
  const fs::path target = scratch("kept.txt");
  io::write_file_atomically(target.string(), "precious");
  const std::size_t before = entries(target.parent_path());
  {
    io::AtomicOutput out(target.string());
    out.stream() << "half-written";
  }  // destroyed without commit, as when an exception unwinds
  EXPECT_EQ(slurp(target), "precious");
  EXPECT_EQ(entries(target.parent_path()), before);
}

TEST(AtomicOutput, KeepsTheModeOfTheFileItReplaces) {
  const fs::path target = scratch("mode.txt");
  io::write_file_atomically(target.string(), "a");
  ::chmod(target.c_str(), 0640);
  io::write_file_atomically(target.string(), "b");
  struct stat st {};
  ASSERT_EQ(::stat(target.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);
}

TEST(AtomicOutput, MissingDirectoryIsAnError) {
  EXPECT_THROW(io::AtomicOutput("/nonexistent-dir-xyz/out.txt"), Error);
}

TEST(AtomicOutput, FullDeviceIsReportedAtCommit) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  // /dev/full's directory is not writable for a temporary, so exercise the
  // checked write path through stdout redirected to /dev/full instead.
  int saved = ::dup(1);
  int full = ::open("/dev/full", O_WRONLY);
  ASSERT_GE(full, 0);
  ::dup2(full, 1);
  bool threw = false;
  try {
    io::AtomicOutput out("-");
    out.stream() << std::string(1 << 17, 'x');
    out.commit();
  } catch (const Error&) {
    threw = true;
  }
  ::dup2(saved, 1);
  ::close(full);
  ::close(saved);
  EXPECT_TRUE(threw);
}

TEST(ReadFile, ErrorsNameTheFile) {
  try {
    io::read_file("/nonexistent/file.pcd");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), "/nonexistent/file.pcd");
  }
  EXPECT_THROW(io::read_file(fs::temp_directory_path().string()), Error);
}

TEST(ReadFile, RefusesFilesOverTheLimit) {
  const fs::path target = scratch("big.bin");
  io::write_file_atomically(target.string(), std::string(1000, 'a'));
  EXPECT_THROW(io::read_file(target.string(), 999), Error);
  EXPECT_EQ(io::read_file(target.string(), 1000).size(), 1000u);
}

TEST(SameFile, SeesThroughDifferentSpellings) {
  const fs::path target = scratch("same.txt");
  io::write_file_atomically(target.string(), "x");
  const std::string other = (target.parent_path() / "." / target.filename()).string();
  EXPECT_TRUE(io::same_file(target.string(), other));
  EXPECT_THROW(io::refuse_output_over_input(other, target.string()), UsageError);
  EXPECT_FALSE(io::same_file("-", "-"));
}

TEST(CommitGroup, AFailedRunKeepsEveryOldFile) {
  const fs::path a = scratch("group-a.txt"), b = scratch("group-b.txt");
  io::write_file_atomically(a.string(), "old a");
  io::write_file_atomically(b.string(), "old b");
  const std::size_t before = entries(a.parent_path());
  try {
    io::CommitGroup group;
    io::write_file_atomically(a.string(), "new a");  // finished, not yet in place
    EXPECT_EQ(slurp(a), "old a");
    throw Error(b.string(), "the second file fails");
  } catch (const Error&) {
  }
  EXPECT_EQ(slurp(a), "old a");
  EXPECT_EQ(slurp(b), "old b");
  EXPECT_EQ(entries(a.parent_path()), before);  // no temporary left behind
}

TEST(CommitGroup, CommitPutsAllInPlaceAndGroupsNest) {
  const fs::path a = scratch("nest-a.txt"), b = scratch("nest-b.txt");
  {
    io::CommitGroup outer;
    {
      io::CommitGroup inner;
      io::write_file_atomically(a.string(), "A");
      inner.commit();  // hands over to the outer group
    }
    io::write_file_atomically(b.string(), "B");
    EXPECT_FALSE(fs::exists(a));
    outer.commit();
  }
  EXPECT_EQ(slurp(a), "A");
  EXPECT_EQ(slurp(b), "B");
  // Without a group, a commit renames at once, as before.
  io::write_file_atomically(a.string(), "again");
  EXPECT_EQ(slurp(a), "again");
}

TEST(AtomicOutput, WritesThroughADeviceInsteadOfReplacingIt) {
  if (!fs::exists("/dev/null") || !fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/null or /dev/full";
  io::write_file_atomically("/dev/null", "discarded");
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
  EXPECT_THROW(io::write_file_atomically("/dev/full", std::string(1 << 17, 'x')), Error);
  EXPECT_TRUE(fs::is_character_file("/dev/full"));
}

TEST(AtomicOutput, SigtermRemovesTheTemporary) {
  const fs::path target = scratch("signalled.txt");
  io::write_file_atomically(target.string(), "old");
  const std::size_t before = entries(target.parent_path());
  die_by_signal(SIGTERM, [&] {
    io::AtomicOutput out(target.string());
    out.stream() << "half" << std::flush;
    signal_self(SIGTERM);
  });
  EXPECT_EQ(slurp(target), "old");
  EXPECT_EQ(entries(target.parent_path()), before);
}

TEST(RunPaths, NoOutputOverAnInputAndNoTwoOutputsShareAFile) {
  const fs::path dir = scratch("run-paths");
  fs::create_directories(dir);
  const fs::path input = dir / "t.ply";
  io::write_file_atomically(input.string(), "terrain");
  fs::remove(dir / "link.ply");
  fs::create_symlink(input, dir / "link.ply");
  auto refused = [](const std::vector<io::NamedPath>& in, const std::vector<io::NamedPath>& out) {
    try {
      io::check_run_paths(in, out);
    } catch (const UsageError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::vector<io::NamedPath> inputs = {{"terrain", input.string()}, {"--cache", (dir / "c.csv").string()}};
  // An output over an input, by name, through ./ and .., and through a link.
  EXPECT_NE(refused(inputs, {{"--mesh-out", input.string()}}).find("--mesh-out"), std::string::npos);
  EXPECT_FALSE(refused(inputs, {{"--log", (dir / "." / "t.ply").string()}}).empty());
  EXPECT_FALSE(refused(inputs, {{"--log", (dir / ".." / dir.filename() / "t.ply").string()}}).empty());
  EXPECT_FALSE(refused(inputs, {{"--log", (dir / "link.ply").string()}}).empty());
  // Two outputs on one file that does not exist yet (the cache of a first run).
  const std::string clash = refused({}, {{"-o", (dir / "c.csv").string()}, {"--cache", (dir / "./c.csv").string()}});
  EXPECT_NE(clash.find("name the same file"), std::string::npos) << clash;
  // ... and an output over a cache that is read and written back.
  EXPECT_FALSE(refused(inputs, {{"-o", (dir / "c.csv").string()}}).empty());
  // A cache read and written back is not its own clash; distinct files pass.
  EXPECT_TRUE(refused(inputs, {{"--cache", (dir / "c.csv").string()}, {"-o", (dir / "g.csv").string()}}).empty());
  // Two outputs on stdout clash; stdin as an input and stdout as an output do not.
  EXPECT_FALSE(refused({}, {{"-o", "-"}, {"--log", "-"}}).empty());
  EXPECT_TRUE(refused({{"input", "-"}}, {{"-o", "-"}}).empty());
  // Devices are written through, not replaced: two outputs may share one.
  if (fs::exists("/dev/null")) EXPECT_TRUE(refused({}, {{"-o", "/dev/null"}, {"--log", "/dev/null"}}).empty());
}

TEST(CommitGroup, SigtermAndSighupRemoveEveryTemporaryOfALargeRun) {
  // cam-sim's views wait in one group until the run ends: thousands of
  // finished temporaries, more than a fixed table of 4096 held (9,702 files
  // were left after a SIGTERM). Every one goes, whatever the signal.
  // On a tmpfs where there is one: each commit syncs its file.
  const fs::path base = fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : scratch("").parent_path();
  for (int sig : {SIGTERM, SIGHUP}) {
    const fs::path dir = base / ("auvsurvey-many-" + std::to_string(::getpid()) + "-" + std::to_string(sig));
    fs::remove_all(dir);
    fs::create_directories(dir);
    die_by_signal(sig, [&] {
      io::CommitGroup group;
      for (int k = 0; k < 5000; ++k) {
        io::AtomicOutput out((dir / ("view-" + std::to_string(k) + ".pcd")).string());
        out.stream() << k;
        out.commit();  // finished, waiting for the group's rename
      }
      signal_self(sig);
    });
    EXPECT_EQ(entries(dir), 0u) << "signal " << sig;
    fs::remove_all(dir);
  }
}

// A spill folder goes with its object, and with the process on SIGTERM:
// files first, then the folder (13 GB of a square kilometre's sorted
// soundings were left in the output folder of a terminated sonar2oct).
TEST(ScratchFolder, RemovedWithItsObjectAndOnSigterm) {
  const fs::path dir = scratch("scratch-folder");
  fs::remove_all(dir);
  {
    io::ScratchFolder spill(dir.string());
    EXPECT_TRUE(fs::is_directory(dir));
    io::write_file_atomically(spill.file("a.spill"), "a");
    std::ofstream(spill.file("b.spill")) << "b";
    EXPECT_TRUE(fs::exists(dir / "b.spill"));
  }
  EXPECT_FALSE(fs::exists(dir));
  die_by_signal(SIGTERM, [&] {
    io::ScratchFolder spill(dir.string());
    for (int k = 0; k < 50; ++k) std::ofstream(spill.file("tile_" + std::to_string(k) + ".spill")) << k;
    signal_self(SIGTERM);
  });
  EXPECT_FALSE(fs::exists(dir));
  // A folder that cannot be made is an Error naming it.
  EXPECT_THROW(io::ScratchFolder("/proc/auvsurvey-no/spill"), Error);
}
