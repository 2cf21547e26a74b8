// libFuzzer targets, one a reader, built with -DAUVSURVEY_FUZZ=ON and clang
// (tests/fuzz/README.md). Each gives the reader arbitrary bytes: a reader may
// refuse them with auvsurvey::Error, and anything else (a crash, a sanitizer
// report, another exception, a hang, a blow-up) is a finding.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/io/csv.hpp"
#include "auvsurvey/io/gsf.hpp"
#include "auvsurvey/io/mesh.hpp"
#include "auvsurvey/io/pcd.hpp"
#include "auvsurvey/io/poses.hpp"
#include "auvsurvey/io/raster.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/io/path.hpp"
#include "auvsurvey/sensors/chessboard.hpp"
#include "auvsurvey/sensors/image.hpp"
#include "auvsurvey/sensors/stereo_calibration.hpp"

namespace {

// Readers that take a path get the bytes through a file of this process's own
// (in /dev/shm where there is one: libFuzzer runs thousands a second).
std::string as_file(const std::string& bytes, const char* extension) {
  static const std::string dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
  const std::string path = dir + "/auvsurvey-fuzz-" + std::to_string(getpid()) + extension;
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

template <typename Body>
void refused_or_read(const Body& body) {
  try {
    body();
  } catch (const auvsurvey::Error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace auvsurvey;
  const std::string bytes(reinterpret_cast<const char*>(data), size);
#if defined(AUVSURVEY_FUZZ_PCD)
  refused_or_read([&] { io::parse_pcd(bytes, "fuzz.pcd"); });
#elif defined(AUVSURVEY_FUZZ_MAP)
  refused_or_read([&] {
    const map::OccupancyMap m = map::read_map_bytes(bytes, "fuzz.ot");
    // What the tools do next with a map they read: bounds and columns.
    if (!m.empty()) {
      Eigen::Vector3d lo, hi;
      m.bounds(lo, hi);
      try {
        m.columns(lo.head<2>(), hi.head<2>(), std::size_t{1} << 20);
      } catch (const UsageError&) {
      }
    }
  });
#elif defined(AUVSURVEY_FUZZ_MESH)
  for (const char* extension : {".ply", ".off", ".obj"}) {
    const std::string path = as_file(bytes, extension);
    refused_or_read([&] { io::read_mesh(path); });
    std::remove(path.c_str());
  }
#elif defined(AUVSURVEY_FUZZ_RASTER)
  const std::string path = as_file(bytes, ".tif");
  refused_or_read([&] { io::read_raster(path); });
  std::remove(path.c_str());
#elif defined(AUVSURVEY_FUZZ_CSV)
  refused_or_read([&] {
    const io::CsvTable table = io::CsvTable::parse(bytes, "fuzz.csv");
    refused_or_read([&] { io::read_poses(table); });
    refused_or_read([&] { io::read_path(table); });
  });
#elif defined(AUVSURVEY_FUZZ_CALIBRATION)
  refused_or_read([&] { sensors::parse_stereo_calibration(bytes, "fuzz.yml"); });
#elif defined(AUVSURVEY_FUZZ_IMAGE)
  const std::string path = as_file(bytes, ".png");
  refused_or_read([&] { sensors::read_image(path); });
  refused_or_read([&] { sensors::parse_pfm(bytes, "fuzz.pfm"); });
  std::remove(path.c_str());
#elif defined(AUVSURVEY_FUZZ_GSF)
  refused_or_read([&] {
    const io::GsfFile file = io::parse_gsf(bytes, "fuzz.gsf");
    // What sonar2oct asks of every ping next.
    for (const io::GsfPing& ping : file.pings)
      for (std::size_t k = 0; k < ping.beams; ++k) (void)ping.beam_valid(k);
  });
#elif defined(AUVSURVEY_FUZZ_IMAGELIST)
  const std::string path = as_file(bytes, ".xml");
  refused_or_read([&] { sensors::read_image_list(path); });
  std::remove(path.c_str());
#else
#error "define one AUVSURVEY_FUZZ_<READER>"
#endif
  return 0;
}
