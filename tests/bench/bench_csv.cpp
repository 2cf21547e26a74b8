// CsvTable::parse against the reference parser it replaced (a string a
// field, a vector a row: tests/unit/io/csv_reference.hpp), side by side in one
// process, runs interleaved, on a soundings table as sonar2oct --soundings-out
// writes it (9 columns of full-precision numbers) and on a path table (7
// short columns). Thread CPU seconds, min / median / max over the
// repetitions; the ratio is reference / ours of the medians (above 1: ours is
// faster). Every run checks that both parsers give the same fields.
//   build/bench/bench_csv [ROWS=400000] [REPETITIONS=7]
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "../unit/io/csv_reference.hpp"
#include "auvsurvey/io/csv.hpp"
#include "timing.hpp"

using namespace auvsurvey;

namespace {

std::string soundings_table(std::size_t rows) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  std::string text = "ping_id,time_s,sensor_x_m,sensor_y_m,sensor_z_m,x_m,y_m,z_m,beam\n";
  for (std::size_t r = 0; r < rows; ++r) {
    const std::size_t ping = r / 200 + 1;
    text += std::to_string(ping) + "," + io::format_double(0.1 * static_cast<double>(ping));
    for (int k = 0; k < 6; ++k) text += "," + io::format_double(u(rng));
    text += "," + std::to_string(r % 200) + "\n";
  }
  return text;
}

std::string path_table(std::size_t rows) {
  std::string text = "x_m,y_m,z_m,yaw_rad,altitude_m,sensor,segment\n";
  for (std::size_t r = 0; r < rows; ++r)
    text += std::to_string(r % 1000) + ".5,12.25,-3," + std::to_string(r % 7) + ",2,camera," +
            std::to_string(r / 1000) + "\n";
  return text;
}

bool same(const io::CsvTable& t, const test_support::ReferenceCsvTable& ref) {
  if (t.header() != ref.header || t.rows() != ref.rows.size()) return false;
  for (std::size_t r = 0; r < t.rows(); ++r)
    for (std::size_t c = 0; c < t.header().size(); ++c)
      if (t.field(r, c) != ref.rows[r][c]) return false;
  return true;
}

void run(const char* what, const std::string& text, int repetitions) {
  std::vector<double> ours, reference;
  bool equal = true;
  for (int i = 0; i < repetitions; ++i) {
    double t0 = bench::cpu_seconds();
    const auto ref = test_support::reference_csv_parse(text, "bench.csv");
    reference.push_back(bench::cpu_seconds() - t0);
    t0 = bench::cpu_seconds();
    const auto table = io::CsvTable::parse(text, "bench.csv");
    ours.push_back(bench::cpu_seconds() - t0);
    equal = equal && same(table, ref);
  }
  const bench::Spread o = bench::spread(ours), r = bench::spread(reference);
  std::printf("%-10s %6.1f MB  reference %.3f / %.3f / %.3f s  ours %.3f / %.3f / %.3f s  ratio %.2f  %s\n", what,
              static_cast<double>(text.size()) / 1e6, r.min, r.median, r.max, o.min, o.median, o.max,
              r.median / o.median, equal ? "same fields" : "FIELDS DIFFER");
  if (!equal) std::exit(1);
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t rows = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 400000;
  const int repetitions = argc > 2 ? std::atoi(argv[2]) : 7;
  std::printf("CsvTable::parse against the reference parser, thread CPU s (min / median / max of %d)\n", repetitions);
  run("soundings", soundings_table(rows), repetitions);
  run("path", path_table(rows), repetitions);
  return 0;
}
