#pragma once
// Figures that say whether a surface looks like a reef at the scales a sonar
// and a camera resolve, computed the same way for real transects (1-D height
// profiles: towed loggers, lines cut from SfM models) and for synthetic
// terrain, so that the two can be set side by side (Makefile.data
// terrain-realism) and the synthetic model calibrated from real data alone.
//
//   chain rugosity at step s   the profile resampled every s metres: the
//                              chain's length over its horizontal length
//                              (the chain-and-tape method of Risk 1972,
//                              with a chain of links s long);
//   detrended s.d. in w        the profile cut into pieces w long, each
//                              piece's least-squares line removed: the
//                              median over pieces of the residuals' s.d.;
//   relief per 20 m            the same with 20 m pieces: the median over
//                              pieces of the residuals' range (max - min);
//   spectral slope             the slope of log power against log
//                              wavenumber of the detrended profile's
//                              periodogram (Hann window) over wavelengths
//                              of 0.05 to 10 m, power averaged in bins of
//                              equal log width so every scale weighs the
//                              same; -1 - 2H for a self-affine profile of
//                              Hurst exponent H (-3 for H = 1, -2 for
//                              Brownian relief).
// A figure a profile's sampling cannot give (steps finer than 0.77 of its
// median spacing, pieces longer than the profile) is NaN.

#include <cstddef>
#include <string>
#include <vector>

#include "auvsurvey/io/raster.hpp"

namespace auvsurvey::terrain {

struct HeightProfile {
  std::vector<double> distance_m;  // horizontal distance along the line, increasing
  std::vector<double> height_m;    // z up
};

struct ProfileFigures {
  double chain_rugosity_2cm, chain_rugosity_10cm, chain_rugosity_50cm;
  double detrended_sd_05m, detrended_sd_1m, detrended_sd_5m;
  double relief_20m;
  double spectral_slope;
};

// Throws Error for a profile with fewer than 8 points or distances that do
// not increase.
ProfileFigures profile_figures(const HeightProfile& profile);

// Pieces of the figures, for tests and other callers.
double median_spacing(const HeightProfile& profile);
// Heights linearly interpolated every `step` metres from the first distance.
std::vector<double> resample(const HeightProfile& profile, double step);
double chain_rugosity(const HeightProfile& profile, double step);
double detrended_sd(const HeightProfile& profile, double window_m);
double detrended_range(const HeightProfile& profile, double window_m);
// Over wavelengths [min_wavelength_m, max_wavelength_m], the finest clipped
// to twice the profile's spacing.
double spectral_slope(const HeightProfile& profile, double min_wavelength_m = 0.05, double max_wavelength_m = 10.0);

// A DEM's row (a west-east line) or column (north-south), no-data cells
// dropped: the 1-D profiles of a 2-D site.
HeightProfile dem_row_profile(const io::Raster& dem, std::size_t row);
HeightProfile dem_column_profile(const io::Raster& dem, std::size_t column);

// Real profiles from the shared data's formats.
// A points table with a column of horizontal distance and one of height
// (the Palau lines: DIST and Z), one profile a LINE_ID when that column exists.
std::vector<HeightProfile> read_points_profiles(const std::string& path, const std::string& distance_column = "DIST",
                                                const std::string& height_column = "Z");
// A table of depths (positive down) with one transect a column, rows
// `spacing_m` apart and empty cells where no sample was taken (the Kenting
// towed-logger transects); heights are the negated depths. Each profile is
// named by its column's header, in `names`.
std::vector<HeightProfile> read_depth_columns(const std::string& path, double spacing_m,
                                              std::vector<std::string>* names = nullptr);

}  // namespace auvsurvey::terrain
