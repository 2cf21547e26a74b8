#pragma once
// Survey checkpoints (survey --checkpoint-every M --checkpoint-dir DIR,
// survey --resume DIR): what a stopped run needs to go on as if it had not
// stopped, in a folder of its own (auvsurvey-formats(5), "Survey
// checkpoint"):
//
//   map-NNNNNN.ot    the map at the checkpoint (an ordinary map file)
//   path-NNNNNN.csv  the camera pass flown so far (a path table)
//   checkpoint       everything else, and the sizes and checksums of the two
//
// A checkpoint is written in that order, each file atomically, and
// `checkpoint` last: renaming it into place is the moment the new checkpoint
// replaces the old, whose map and path are removed only after. A run killed
// at any point leaves one whole checkpoint, the old or the new.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "auvsurvey/io/mesh.hpp"
#include "auvsurvey/map/occupancy_map.hpp"
#include "auvsurvey/core/path.hpp"
#include "auvsurvey/survey/survey.hpp"
#include "auvsurvey/terrain/terrain.hpp"

namespace auvsurvey::survey {

struct Checkpoint {
  std::size_t index = 0;                // 0, 1, ...: the checkpoint's number in its folder
  std::vector<std::string> arguments;   // the run's options as given (resume_arguments)
  std::string directory;                // the folder the run was started in (absolute)
  std::string version;                  // of the build that wrote it
  std::uint64_t terrain = 0;            // terrain_fingerprint of the run's terrain
  // The log's text up to the checkpoint; its size is the log's position.
  std::string log;
  // The last row's reconstruction, for --mesh-out (empty when not asked for).
  io::TriangleMesh mesh;
  SurveyState state;
};

struct StoredCheckpoint {
  Checkpoint checkpoint;
  std::optional<map::OccupancyMap> map;  // always set by read_checkpoint
  Path path;
};

// Writes `checkpoint` with `map` and `path` into `folder` (made when
// missing), as the next after the one there, and removes the one it
// replaces and any temporary a killed write left. Throws Error.
void write_checkpoint(const std::string& folder, Checkpoint checkpoint, const map::OccupancyMap& map,
                      const Path& path);

// The checkpoint in `folder`, its map and path checked against the sizes and
// checksums it holds. Throws Error naming the file that is missing, damaged
// or of another version.
StoredCheckpoint read_checkpoint(const std::string& folder);

// The checkpoint file alone, checked (its options, folder, version), without
// reading the map: what survey needs before it parses a resumed run's options.
Checkpoint read_checkpoint_options(const std::string& folder);

// True when `folder` holds a checkpoint file (whole or not).
bool has_checkpoint(const std::string& folder);

// Holds `folder` (made when missing) for one run: an exclusive lock on its
// file .lock for the object's life, so that two runs (a resume started
// twice, a grid job run by two drivers) never write one checkpoint. Throws
// Error when another process holds it.
class CheckpointLock {
 public:
  explicit CheckpointLock(const std::string& folder);
  ~CheckpointLock();
  CheckpointLock(const CheckpointLock&) = delete;
  CheckpointLock& operator=(const CheckpointLock&) = delete;

 private:
  int fd_ = -1;
};

// A fingerprint of the terrain's mesh and DEM: a resumed run must fly over
// the terrain its checkpoint was made on.
std::uint64_t terrain_fingerprint(const terrain::Terrain& terrain);

// The command line of a resumed run. `given` is this call's arguments
// (without argv[0]); `stored` a checkpoint's. The options that change
// nothing in the outputs (-q, --quiet, -j N, --threads N) come from `given`;
// all others come from `stored`, and `given` may name them only by repeating
// them exactly as stored (a script that appends --resume to its own command
// line). Anything else given is a UsageError: a resumed run cannot change
// what it computes. The result ends in "--resume DIR".
std::vector<std::string> resume_arguments(const std::vector<std::string>& given, const std::vector<std::string>& stored);

// `arguments` less -q, --quiet, -j/--threads and their values, and
// --resume with its folder: what a checkpoint stores as the run's options.
std::vector<std::string> stored_arguments(const std::vector<std::string>& arguments);

// The folder named by --resume DIR or --resume=DIR in `arguments`, or nullopt.
std::optional<std::string> resume_folder(const std::vector<std::string>& arguments);

}  // namespace auvsurvey::survey
