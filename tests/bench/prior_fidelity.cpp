// prior_fidelity: the statistics of examples/experiments/prior-fidelity.sh,
// one CSV row for one window size. Not a benchmark and not a tool: glue for
// the experiment, over three files the tools write:
//   --windows  mesh-eval --windows-out of the prior against the true mesh
//              (recon_rugosity, truth_rugosity per window);
//   --fast     oct-rugosity -r W -w W of the prior (its fast rugosity, one
//              cell a window: the cell's centre lies in one window);
//   --mask     terrain-make --reef-mask (reef weight 0 sand .. 1 reef), optional.
// A window is reef when its mean reef weight is at least --reef, sand when at
// most --sand, neither otherwise (left out of the reef/sand figures).
//   prior_fidelity --kind K --top T --window W --windows F --fast F [--mask F] [--reef 0.5] [--sand 0.1] [--header]
//   prior_fidelity --header     (the header alone)
#include <auvsurvey/io/csv.hpp>
#include <auvsurvey/io/raster.hpp>
#include <auvsurvey/metrics/infogain.hpp>
#include <auvsurvey/metrics/rank_agreement.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

using namespace auvsurvey;

namespace {

struct Window {
  double fast = NAN, recon = NAN, truth = NAN, reef = NAN;
};

// Mean reef weight of the mask cells whose centres lie in [x0, x1) x [y0, y1).
double mean_weight(const io::Raster& mask, double x0, double y0, double x1, double y1) {
  const auto c0 = static_cast<long>(std::ceil((x0 - mask.x_min) / mask.dx - 0.5));
  const auto c1 = static_cast<long>(std::ceil((x1 - mask.x_min) / mask.dx - 0.5));
  const auto r0 = static_cast<long>(std::ceil((mask.y_max - y1) / mask.dy - 0.5));
  const auto r1 = static_cast<long>(std::ceil((mask.y_max - y0) / mask.dy - 0.5));
  double sum = 0.0;
  std::size_t n = 0;
  for (long r = std::max(0L, r0); r < std::min(static_cast<long>(mask.rows), r1); ++r)
    for (long c = std::max(0L, c0); c < std::min(static_cast<long>(mask.cols), c1); ++c) {
      const float v = mask.bands[0][static_cast<std::size_t>(r) * mask.cols + static_cast<std::size_t>(c)];
      if (std::isfinite(v)) {
        sum += v;
        ++n;
      }
    }
  return n ? sum / static_cast<double>(n) : NAN;
}

int run(int argc, char** argv) {
  std::map<std::string, std::string> arg;
  bool header = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--header") {
      header = true;
    } else if (a.rfind("--", 0) == 0 && i + 1 < argc) {
      arg[a.substr(2)] = argv[++i];
    } else {
      throw std::invalid_argument("unexpected argument '" + a + "'");
    }
  }
  const std::vector<std::string> columns = {
      "kind", "top", "window_m", "windows", "reef_windows", "sand_windows", "prior_mse",
      "spearman_fast_truth", "spearman_fast_truth_reef", "auc_reef_sand", "spearman_recon_truth",
      "share_top_fast", "share_top_truth"};
  // The row goes through the writer (its number format and empty fields);
  // the header it always writes is kept only with --header.
  std::ostringstream text;
  io::CsvWriter csv(text, columns);
  auto emit = [&] {
    const std::string all = text.str();
    std::cout << (header ? all : all.substr(all.find('\n') + 1));
  };
  if (header && !arg.count("windows")) {
    emit();
    return 0;
  }
  for (const char* need : {"kind", "top", "window", "windows", "fast"})
    if (!arg.count(need)) throw std::invalid_argument(std::string("--") + need + " is needed");
  const double w = std::stod(arg["window"]);
  const double reef_at = arg.count("reef") ? std::stod(arg["reef"]) : 0.5;
  const double sand_at = arg.count("sand") ? std::stod(arg["sand"]) : 0.1;

  // Windows by the cell of the window lattice their centre lies in.
  std::map<std::pair<long, long>, Window> windows;
  auto key = [w](double x, double y) {
    return std::make_pair(static_cast<long>(std::floor(x / w)), static_cast<long>(std::floor(y / w)));
  };
  const io::CsvTable truth = io::CsvTable::read(arg["windows"]);
  const std::size_t c_size = truth.column("size_m"), c_x = truth.column("x_m"), c_y = truth.column("y_m"),
                    c_recon = truth.column("recon_rugosity"), c_truth = truth.column("truth_rugosity");
  for (std::size_t r = 0; r < truth.rows(); ++r) {
    if (std::abs(truth.number(r, c_size) - w) > 1e-9) continue;
    const auto recon = truth.optional_number(r, c_recon), t = truth.optional_number(r, c_truth);
    if (!recon || !t || !std::isfinite(*recon) || !std::isfinite(*t)) continue;
    Window& win = windows[key(truth.number(r, c_x), truth.number(r, c_y))];
    win.recon = *recon;
    win.truth = *t;
  }
  const io::CsvTable fast = io::CsvTable::read(arg["fast"]);
  const std::size_t f_x = fast.column("x_m"), f_y = fast.column("y_m"), f_r = fast.column("rugosity");
  for (std::size_t r = 0; r < fast.rows(); ++r) {
    const auto v = fast.optional_number(r, f_r);
    if (!v || !std::isfinite(*v)) continue;
    const auto it = windows.find(key(fast.number(r, f_x), fast.number(r, f_y)));
    if (it != windows.end()) it->second.fast = *v;
  }
  std::optional<io::Raster> mask;
  if (arg.count("mask")) mask = io::read_raster(arg["mask"]);

  std::vector<double> f, rc, t, err, f_reef, t_reef, f_sand;
  std::size_t reef = 0, sand = 0;
  for (auto& [k, win] : windows) {
    if (!std::isfinite(win.fast) || !std::isfinite(win.truth)) continue;
    f.push_back(win.fast);
    rc.push_back(win.recon);
    t.push_back(win.truth);
    err.push_back((win.recon - win.truth) * (win.recon - win.truth));
    if (!mask) continue;
    const double x0 = static_cast<double>(k.first) * w, y0 = static_cast<double>(k.second) * w;
    const double m = mean_weight(*mask, x0, y0, x0 + w, y0 + w);
    if (m >= reef_at) {
      ++reef;
      f_reef.push_back(win.fast);
      t_reef.push_back(win.truth);
    } else if (m <= sand_at) {
      ++sand;
      f_sand.push_back(win.fast);
    }
  }
  double mse = 0.0;
  for (double e : err) mse += e;
  if (!err.empty()) mse /= static_cast<double>(err.size());
  csv << arg["kind"] << arg["top"] << w << f.size();
  if (mask)
    csv << reef << sand;
  else
    csv.empty().empty();
  csv << mse << metrics::spearman(f, t) << metrics::spearman(f_reef, t_reef)
      << metrics::mann_whitney_auc(f_reef, f_sand) << metrics::spearman(rc, t)
      << metrics::top_fraction_share(f, err, 0.25) << metrics::top_fraction_share(t, err, 0.25);
  csv.end_row();
  emit();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "prior_fidelity: " << e.what() << "\n";
    return 1;
  }
}
