#pragma once
// One default for each quantity several stages and tools share, so that a
// library caller and every tool get the same behaviour (auvsurvey(7), "Units
// and defaults", lists them). The option structs take their field defaults
// from here; the tools' shared option adders (cli/tool.hpp) show them.
//
// Units: lengths in metres, angles on the command line in degrees, headings
// counter-clockwise from +x (east) as the path tables' yaw_rad counts them.
// Files keep their documented units (yaw_rad, roll_rad, ...).

namespace auvsurvey::defaults {

// The vehicle's heading at the start of a camera pass, degrees from +x: north,
// up the site from its south edge, where the examples and the grid start.
inline constexpr double kStartHeadingDeg = 90.0;

// The fast rugosity's support window, metres, wherever a fast rugosity is
// taken (oct-rugosity, the planners' ranking, the prior's value for informed).
// 2 m: the window the planners were measured with (issue 25's grid), and over
// the sonar prior it ranks the 1 m truth better than 1 m windows do (Spearman
// 0.708 against 0.648 over all windows, 0.575 against 0.358 over the reef:
// make -f Makefile.data prior-fidelity), while 20 columns of 0.1 m still
// resolve a reef patch. The score's surface-area windows are another quantity
// (--windows, 0.5,1,2,4 m).
inline constexpr double kRugosityWindowM = 2.0;

// The top surface of a map's columns, wherever one is read (the fast rugosity,
// the planners, the score's reconstruction): the sub-voxel top, because the
// paper's voxel centres quantise heights to the voxel edge and draw rings
// (a held-out camera map told reef from sand windows at AUC 0.55 by the voxel
// top, 0.97 by the sub-voxel top). "voxel" gives the paper's.
inline constexpr const char* kTopSurfaceName = "subvoxel";

// The score's reconstruction of a map (survey's and mesh-eval's --recon): a
// height field of the map's top surface, because every rugosity window then
// scores by its own columns alone (tiles give the whole site's numbers) and
// because on the sub-voxel top it was closer to the truth than Poisson on the
// main job and three more sites (30 x 30 m, uneven seeds 2 and 5, even seed
// 3, 80 m informed surveys): mean distance to the truth 0.0101/0.0060/0.0172/
// 0.0096 m against Poisson's 0.0101/0.0061/0.0181/0.0097, 1 m site rugosity
// MSE 0.0072/0.00005/0.032/0.0061 against 0.0090/0.00016/0.036/0.0066, in a
// third to a fifth of the time. "poisson" gives the paper's (survey(1)).
inline constexpr const char* kReconstructionName = "heightfield";

// Multibeam pings per second at 1 m/s: a ping every 0.1 m, the map's voxel
// edge, so every voxel row along the track gets one (2 Hz left four in five
// without).
inline constexpr double kPingRateHz = 10.0;
inline constexpr double kSpeedMps = 1.0;

// The two passes of a survey. The sonar pass flies high and wide, the camera
// pass low and tight; plan-path's patterns take the sonar pass's, its methods
// the camera pass's.
inline constexpr double kSonarAltitudeM = 10.0;
inline constexpr double kSonarTurnRadiusM = 5.0;
inline constexpr double kSwathDeg = 60.0;
inline constexpr double kLaneOverlap = 0.2;
inline constexpr double kCameraAltitudeM = 3.0;
inline constexpr double kCameraTurnRadiusM = 1.5;

// The paper's stereo camera.
inline constexpr int kImageWidthPx = 1024;
inline constexpr int kImageHeightPx = 768;
inline constexpr double kHfovDeg = 60.0;
inline constexpr double kBaselineM = 0.12;
// The valid field of view, degrees (inclusive): below 1 degree a 1024 px image
// at 3 m sees under 5 cm, past 179 the focal length is under a pixel.
inline constexpr double kHfovMinDeg = 1.0;
inline constexpr double kHfovMaxDeg = 179.0;

}  // namespace auvsurvey::defaults
