// malform: writes N malformed variants of a valid file, for the malformed-input
// suite (tests/malformed). Each variant is one seeded mutation of the kind
// that breaks readers: a truncation, flipped bytes, a number replaced by an
// edge value (0, -1, 2^31, 2^32, 2^63, nan, inf, 1e400, empty), a line
// deleted, repeated or swapped, a very long line, zeroed bytes, trailing
// garbage. The same seed gives the same variants.
// usage: malform FILE N SEED OUTDIR   (writes OUTDIR/<stem>-<k>.<ext>)
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <string>
#include <vector>

namespace {

const char* const kEdgeNumbers[] = {"0",    "-1",   "2147483648", "4294967296", "9223372036854775808",
                                    "nan",  "-inf", "inf",        "1e400",      "-1e400",
                                    "",     "1e308", "65535",     "100000",     "-2147483649",
                                    "0.0",  "1e-320", "abc",      "18446744073709551616", "3.4e38"};

std::vector<std::pair<std::size_t, std::size_t>> lines_of(const std::string& s) {
  std::vector<std::pair<std::size_t, std::size_t>> lines;
  std::size_t start = 0;
  while (start < s.size()) {
    std::size_t end = s.find('\n', start);
    if (end == std::string::npos) end = s.size();
    lines.emplace_back(start, end + 1 > s.size() ? s.size() : end + 1);
    start = end + 1;
  }
  return lines;
}

// Spans of text that look like numbers.
std::vector<std::pair<std::size_t, std::size_t>> numbers_of(const std::string& s) {
  std::vector<std::pair<std::size_t, std::size_t>> spans;
  for (std::size_t i = 0; i < s.size();) {
    auto digit = [&](std::size_t k) { return k < s.size() && s[k] >= '0' && s[k] <= '9'; };
    if (digit(i) || ((s[i] == '-' || s[i] == '.') && digit(i + 1))) {
      std::size_t j = i + 1;
      while (j < s.size() && (digit(j) || s[j] == '.' || s[j] == 'e' || s[j] == 'E' || s[j] == '-' || s[j] == '+'))
        ++j;
      spans.emplace_back(i, j);
      i = j;
    } else {
      ++i;
    }
  }
  return spans;
}

std::string mutate(const std::string& in, std::mt19937_64& rng) {
  auto pick = [&](std::size_t n) { return n == 0 ? std::size_t{0} : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng); };
  std::string s = in;
  // Text-aware mutations aim at the header: most of them in the first 2 kB.
  const std::size_t head = std::min<std::size_t>(s.size(), 2048);
  switch (pick(10)) {
    case 0:  // truncation
      s.resize(pick(s.size() + 1));
      break;
    case 1: {  // flipped bytes, 1 to 8
      const std::size_t n = 1 + pick(8);
      for (std::size_t k = 0; k < n && !s.empty(); ++k) s[pick(pick(2) ? head : s.size())] ^= static_cast<char>(1u << pick(8));
      break;
    }
    case 2:
    case 3: {  // a number replaced by an edge value
      auto spans = numbers_of(s.substr(0, pick(2) ? head : s.size()));
      if (spans.empty()) {
        s.insert(pick(s.size() + 1), kEdgeNumbers[pick(std::size(kEdgeNumbers))]);
        break;
      }
      const auto [b, e] = spans[pick(spans.size())];
      s.replace(b, e - b, kEdgeNumbers[pick(std::size(kEdgeNumbers))]);
      break;
    }
    case 4: {  // a line deleted
      auto lines = lines_of(s);
      if (lines.empty()) break;
      const auto [b, e] = lines[pick(std::min<std::size_t>(lines.size(), pick(2) ? 16 : lines.size()))];
      s.erase(b, e - b);
      break;
    }
    case 5: {  // a line repeated (a duplicated key)
      auto lines = lines_of(s);
      if (lines.empty()) break;
      const auto [b, e] = lines[pick(std::min<std::size_t>(lines.size(), pick(2) ? 16 : lines.size()))];
      s.insert(b, s.substr(b, e - b));
      break;
    }
    case 6: {  // two lines swapped
      auto lines = lines_of(s);
      if (lines.size() < 2) break;
      std::size_t i = pick(std::min<std::size_t>(lines.size(), 16)), j = pick(lines.size());
      if (i > j) std::swap(i, j);
      if (i == j) break;
      const std::string a = s.substr(lines[i].first, lines[i].second - lines[i].first);
      const std::string b = s.substr(lines[j].first, lines[j].second - lines[j].first);
      s = s.substr(0, lines[i].first) + b + s.substr(lines[i].second, lines[j].first - lines[i].second) + a +
          s.substr(lines[j].second);
      break;
    }
    case 7: {  // a very long line
      auto lines = lines_of(s);
      const std::size_t at = lines.empty() ? 0 : lines[pick(lines.size())].first;
      s.insert(at, std::string(100000 + pick(100000), pick(2) ? '9' : 'x') + "\n");
      break;
    }
    case 8: {  // zeroed bytes
      if (s.empty()) break;
      const std::size_t b = pick(s.size()), n = std::min(s.size() - b, 1 + pick(64));
      s.replace(b, n, std::string(n, '\0'));
      break;
    }
    default: {  // trailing garbage, or a second copy of the file
      if (pick(2)) s += in;
      else for (std::size_t k = 0, n = 1 + pick(64); k < n; ++k) s += static_cast<char>(pick(256));
      break;
    }
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::cerr << "usage: malform FILE N SEED OUTDIR\n";
    return 2;
  }
  const std::filesystem::path file(argv[1]), outdir(argv[4]);
  const long n = std::atol(argv[2]);
  const unsigned long long seed = std::strtoull(argv[3], nullptr, 10);
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    std::cerr << "malform: " << file.string() << ": cannot open\n";
    return 1;
  }
  const std::string original((std::istreambuf_iterator<char>(in)), {});
  std::filesystem::create_directories(outdir);
  for (long k = 0; k < n; ++k) {
    const std::uint32_t name_hash = static_cast<std::uint32_t>(std::hash<std::string>{}(file.filename().string()));
    std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                      static_cast<std::uint32_t>(k), name_hash};
    std::mt19937_64 rng(seq);
    const std::string variant = mutate(original, rng);
    char index[16];
    std::snprintf(index, sizeof index, "-%04ld", k);
    const std::filesystem::path out = outdir / (file.stem().string() + index + file.extension().string());
    std::ofstream o(out, std::ios::binary);
    o.write(variant.data(), static_cast<std::streamsize>(variant.size()));
    if (!o) {
      std::cerr << "malform: " << out.string() << ": cannot write\n";
      return 1;
    }
  }
  return 0;
}
