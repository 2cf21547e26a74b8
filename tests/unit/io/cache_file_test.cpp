#include "auvsurvey/io/cache_file.hpp"

#include <gtest/gtest.h>

#include <string>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/hash.hpp"

using namespace auvsurvey;

// FNV-1a's published test vectors: the one checksum is the standard one.
TEST(Fnv1a, KnownValues) {
  EXPECT_EQ(fnv1a(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(fnv1a("foobar"), 0x85944171f73967e8ULL);
  Fnv1a f;
  f.bytes("foo", 3);
  f.bytes("bar", 3);
  EXPECT_EQ(f.value(), fnv1a("foobar"));
}

TEST(CacheFile, FramesAndReadsBackTextAndBinaryBodies) {
  for (const std::string body : {std::string("lattice 0 0 1 2 2\nend\n"), std::string("\0\n\x01\xff\nchecksum ", 14),
                                 std::string()}) {
    const std::string file = io::frame_cache("test", 3, body);
    EXPECT_EQ(file.rfind("# auvsurvey test cache 3\n", 0), 0u);
    EXPECT_EQ(file, io::frame_cache("test", 3, body));  // the same bytes every time
    const auto back = io::cache_body(file, "test", 3, "t.cache");
    ASSERT_TRUE(back);
    EXPECT_EQ(*back, body);
    // The last 26 bytes: the checksum line over all before it.
    char line[27];
    std::snprintf(line, sizeof line, "checksum %016llx\n",
                  static_cast<unsigned long long>(fnv1a(file.substr(0, file.size() - 26))));
    EXPECT_EQ(file.substr(file.size() - 26), line);
  }
}

TEST(CacheFile, AnotherVersionIsAMissAndDamageAnError) {
  const std::string file = io::frame_cache("test", 3, "records\n");
  // Older, newer, and an earlier framing the caller names: a miss.
  EXPECT_FALSE(io::cache_body(io::frame_cache("test", 2, "old\n"), "test", 3, "t"));
  EXPECT_FALSE(io::cache_body(io::frame_cache("test", 12, "new\n"), "test", 3, "t"));
  EXPECT_FALSE(io::cache_body("# auvsurvey test cache 1\nno checksum at all", "test", 3, "t"));
  EXPECT_FALSE(io::cache_body(std::string("auvsurvey-test-cache 2\n\x01\x02", 25), "test", 3, "t",
                              "auvsurvey-test-cache "));
  // Not this cache, truncated, damaged: one-line errors naming the file.
  auto error = [](const std::string& bytes) {
    try {
      io::cache_body(bytes, "test", 3, "t.cache");
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), "t.cache");
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
      return std::string(e.message());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(error(""), "not an auvsurvey test cache (its first line must be '# auvsurvey test cache 3')");
  EXPECT_EQ(error(io::frame_cache("other", 3, "records\n")).rfind("not an auvsurvey test cache", 0), 0u);
  EXPECT_EQ(error("# auvsurvey test cache x\n"), error(""));
  for (std::size_t cut : {std::size_t{25}, file.size() / 2, file.size() - 1})
    EXPECT_EQ(error(file.substr(0, cut)), "truncated test cache: no 'checksum' line at its end") << cut;
  // Every single-bit flip past the first line is caught.
  const std::size_t first = file.find('\n') + 1;
  for (std::size_t at = first; at < file.size(); ++at)
    for (int bit = 0; bit < 8; ++bit) {
      std::string flipped = file;
      flipped[at] = static_cast<char>(flipped[at] ^ (1 << bit));
      const std::string what = error(flipped);
      EXPECT_NE(what, "accepted") << at << " " << bit;
    }
  EXPECT_EQ(error(file.substr(0, first) + "recordz\n" + file.substr(file.size() - 26)),
            "test cache damaged: its checksum does not match its content");
}
