// The command line outputs record (core/provenance.hpp): quoted so that a
// shell reads it back, without what changes no output.
#include <gtest/gtest.h>

#include "auvsurvey/core/provenance.hpp"
#include "auvsurvey/version.hpp"

using namespace auvsurvey;

TEST(Provenance, WordsAreQuotedOnlyWhereAShellNeedsIt) {
  EXPECT_EQ(shell_quote("map.ot"), "map.ot");
  EXPECT_EQ(shell_quote("--area=0,0,20,30"), "--area=0,0,20,30");
  EXPECT_EQ(shell_quote("EPSG:32658"), "EPSG:32658");
  EXPECT_EQ(shell_quote("my map.ot"), "'my map.ot'");
  EXPECT_EQ(shell_quote("it's"), "'it'\\''s'");
  EXPECT_EQ(shell_quote(""), "''");
  EXPECT_EQ(shell_quote("$HOME"), "'$HOME'");
}

TEST(Provenance, TheCommandLeavesOutOutputsThreadsAndQuiet) {
  const char* argv[] = {"/usr/bin/oct-rugosity", "-q", "-j", "3", "--threads=2", "-j4", "map one.ot",
                        "-o",                    "r.tif", "--output", "r.png", "--output=r.csv", "-oq.csv",
                        "-w",                    "2", "--", "-o"};
  set_command_line("oct-rugosity", static_cast<int>(std::size(argv)), argv);
  const Provenance p = provenance();
  EXPECT_EQ(p.command, "oct-rugosity 'map one.ot' -w 2 -- -o");
  EXPECT_EQ(p.version, kVersion);
}

// A job of a map set's rows writes the tiles the sequential run would, byte
// for byte: --tile-row picks which outputs, not what they hold.
TEST(Provenance, TheCommandLeavesOutTheTileRow) {
  const char* argv[] = {"sonar2oct", "-t", "reef", "--tile-row", "3", "--tile-row=-2", "-o", "set/", "path.csv"};
  set_command_line("sonar2oct", static_cast<int>(std::size(argv)), argv);
  EXPECT_EQ(provenance().command, "sonar2oct -t reef path.csv");
}

TEST(Provenance, TheCommandLeavesOutTheMapsCache) {
  const char* argv[] = {"plan-path", "-m", "informed", "--maps-cache", "c", "--maps-cache=d", "set/"};
  set_command_line("plan-path", static_cast<int>(std::size(argv)), argv);
  EXPECT_EQ(provenance().command, "plan-path -m informed set/");
}

TEST(Provenance, TheCommandLeavesOutTheHoldHeight) {
  const char* argv[] = {"oct-infogain", "--hold-z", "-0.25", "--hold-z=1.5", "set/", "--tile-row", "2"};
  set_command_line("oct-infogain", static_cast<int>(std::size(argv)), argv);
  EXPECT_EQ(provenance().command, "oct-infogain set/");
}
