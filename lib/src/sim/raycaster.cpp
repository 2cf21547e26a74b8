#include "auvsurvey/sim/raycaster.hpp"

#include <embree3/rtcore.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "auvsurvey/core/error.hpp"
#include "auvsurvey/core/format.hpp"

namespace auvsurvey::sim {

namespace {

const char* embree_error_name(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE: return "no error";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
    default: return "unknown error";
  }
}

void check_device(RTCDevice device, const char* what) {
  const RTCError code = rtcGetDeviceError(device);
  if (code != RTC_ERROR_NONE) throw Error(std::string("Embree: ") + what + ": " + embree_error_name(code));
}

bool finite(const Eigen::Vector3d& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

// Embree aborts the process (an assertion, not an error code) on a ray whose
// float origin exceeds ~1.8e18, and loses all precision long before: rays and
// meshes are kept within 10,000 km of the mesh's centre, beyond any survey.
constexpr double kMaxReach = 1e7;

// The tie rule. Where a ray meets several triangles at the same float
// distance (through a shared edge or vertex, or where surfaces meet), which
// one Embree reports depends on the order its BVH visits them, so two scenes
// holding the same triangles (the whole mesh and a chunk of it) may report
// different ones, and their hits differ in the last bits. A ray therefore
// takes, among the triangles Embree finds at its nearest float distance, the
// one of lowest face index: after the closest-hit query (where the hit lies on
// an edge of its triangle, near_an_edge), a second query over a short
// stretch around that distance collects every hit there through a
// filter that rejects them all (so Embree skips none), and the lowest
// (distance, face) pair wins. The stretch is far wider than the float
// rounding of any distance, so the collected set, and the winner, depend only
// on the triangles and the ray, not on the scene. (An Embree filter in the
// closest-hit query alone would not do: a hit at the same distance as the one
// held may be dropped by the box tests before a filter sees it.) One case
// stays the tree's: a ray with an exactly zero x or y direction whose origin
// lies on a plane x or y = const through vertices runs along faces of the
// tree's boxes, and the box test then culls the triangles on one side, which
// triangles depending on the grouping (unit TiledRaycasterTest says so).
struct TieContext {
  RTCIntersectContext base;  // first: Embree hands the filter a pointer to it
  float distance;
  unsigned face;
};

void keep_lowest(const RTCFilterFunctionNArguments* args) {
  auto* tie = reinterpret_cast<TieContext*>(args->context);
  const float t = RTCRayN_tfar(args->ray, args->N, 0);  // the candidate's distance while the filter runs
  const unsigned face = RTCHitN_primID(args->hit, args->N, 0);
  if (t < tie->distance || (t == tie->distance && face < tie->face)) {
    tie->distance = t;
    tie->face = face;
  }
  args->valid[0] = 0;  // rejected: tfar stays, and the rest of the stretch is searched
}

// Whether a hit may tie: Embree's triangle test is watertight (a ray
// passes inside two triangles sharing an edge only exactly on that edge), so
// triangles meeting only at shared edges and vertices tie only where the ray
// meets the reported one on its boundary, where a barycentric coordinate is
// zero (to within its float rounding, ~1e-7; 1e-4 leaves room). Elsewhere,
// the second query would find no other triangle at that distance (unless two
// sheets of the mesh cross or coincide there, which a terrain's do not), so it
// is skipped.
bool near_an_edge(float u, float v) { return std::min({u, v, 1.0f - u - v}) <= 1e-4f; }

// Half the stretch searched around the nearest distance t: 1e-5 relative
// (100 ulps of a float), at least 1e-6 m.
float tie_stretch(float t) { return 1e-6f + 1e-5f * t; }

}  // namespace

struct Raycaster::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  // Embree intersects in float; subtracting the mesh's centre first keeps
  // millimetres for georeferenced meshes whose coordinates are 1e5..1e6 m.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  // Double copies for exact hit normals (the float geometric normal of a
  // recentred triangle is good only to ~1e-7 relative).
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }

  std::optional<Hit> intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                               double max_range) const {
    if (!finite(origin) || !finite(direction)) throw Error("ray origin or direction is not finite");
    const double length = direction.norm();
    if (!(length > 0.0)) throw Error("ray direction has zero length");
    const Eigen::Vector3d dir = direction / length;
    const Eigen::Vector3d local = origin - centre;
    if (!(local.cwiseAbs().maxCoeff() <= kMaxReach))
      throw Error("ray origin (" + human_number(origin.x()) + ", " + human_number(origin.y()) + ", " +
                  human_number(origin.z()) + ") is more than 10,000 km from the terrain");

    RTCRayHit query;
    query.ray.org_x = static_cast<float>(local.x());
    query.ray.org_y = static_cast<float>(local.y());
    query.ray.org_z = static_cast<float>(local.z());
    query.ray.dir_x = static_cast<float>(dir.x());
    query.ray.dir_y = static_cast<float>(dir.y());
    query.ray.dir_z = static_cast<float>(dir.z());
    query.ray.tnear = 0.0f;
    query.ray.tfar = max_range > 0.0 ? static_cast<float>(max_range) : std::numeric_limits<float>::infinity();
    query.ray.time = 0.0f;
    query.ray.mask = 0xFFFFFFFFu;
    query.ray.id = 0;
    query.ray.flags = 0;
    query.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    query.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;

    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    rtcIntersect1(scene, &context, &query);
    if (query.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;

    TieContext tie;
    tie.distance = query.ray.tfar;
    tie.face = query.hit.primID;
    if (near_an_edge(query.hit.u, query.hit.v)) {
      rtcInitIntersectContext(&tie.base);
      tie.base.filter = keep_lowest;
      RTCRayHit again;
      again.ray = query.ray;
      again.ray.tnear = std::max(0.0f, tie.distance - tie_stretch(tie.distance));
      again.ray.tfar = tie.distance + tie_stretch(tie.distance);
      again.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      again.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene, &tie.base, &again);
    }

    Hit hit;
    hit.face = static_cast<int>(tie.face);
    const Eigen::Vector3i& f = faces[tie.face];
    const Eigen::Vector3d& a = vertices[f[0]];
    const Eigen::Vector3d& b = vertices[f[1]];
    const Eigen::Vector3d& c = vertices[f[2]];
    Eigen::Vector3d normal = (b - a).cross(c - a);
    const double area2 = normal.norm();
    // Refine the float distance against the double plane of the face: exact
    // for the analytic cases and free of the float rounding at large offsets.
    double distance = tie.distance;
    if (area2 > 0.0) {
      normal /= area2;
      const double denom = normal.dot(dir);
      if (std::abs(denom) > 1e-12) {
        const double refined = normal.dot(a - origin) / denom;
        if (std::isfinite(refined) && std::abs(refined - distance) < 1e-3 * (1.0 + distance)) distance = refined;
      }
      if (normal.dot(dir) > 0.0) normal = -normal;
    } else {
      normal = -dir;
    }
    hit.distance = distance;
    hit.traced_distance = tie.distance;
    hit.point = origin + distance * dir;
    hit.normal = normal;
    return hit;
  }
};

Raycaster::Raycaster(const io::TriangleMesh& mesh) : Raycaster(mesh, Eigen::Vector3d::Constant(std::nan(""))) {}

Raycaster::Raycaster(const io::TriangleMesh& mesh, const Eigen::Vector3d& centre) : impl_(std::make_unique<Impl>()) {
  const std::size_t n = mesh.vertices.size();
  if (n > static_cast<std::size_t>(std::numeric_limits<int>::max()) ||
      mesh.faces.size() > static_cast<std::size_t>(std::numeric_limits<unsigned>::max() / 2))
    throw Error("mesh too large for the ray caster");
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const auto& v : mesh.vertices) {
    if (!finite(v)) throw Error("mesh vertex is not finite");
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  for (const auto& f : mesh.faces)
    for (int k = 0; k < 3; ++k)
      if (f[k] < 0 || static_cast<std::size_t>(f[k]) >= n) throw Error("mesh face index out of range");
  if (n > 0 && !((hi - lo).maxCoeff() <= 2.0 * kMaxReach)) throw Error("mesh spans more than 20,000 km");
  if (finite(centre)) {
    if (n > 0 && !((hi - centre).cwiseAbs().maxCoeff() <= 2.0 * kMaxReach &&
                   (lo - centre).cwiseAbs().maxCoeff() <= 2.0 * kMaxReach))
      throw Error("mesh lies more than 20,000 km from the given centre");
    impl_->centre = centre;
  } else if (n > 0) {
    impl_->centre = 0.5 * (lo + hi);
  }
  impl_->vertices = mesh.vertices;
  impl_->faces = mesh.faces;

  // One build thread: Embree's parallel builders may order the BVH by the
  // thread schedule, and a ray through a shared edge could then report the
  // other face; one thread keeps every run byte-identical. Tracing is not
  // affected (callers may trace from their own threads).
  impl_->device = rtcNewDevice("threads=1");
  if (!impl_->device) throw Error(std::string("Embree: cannot create a device: ") + embree_error_name(rtcGetDeviceError(nullptr)));
  impl_->scene = rtcNewScene(impl_->device);
  check_device(impl_->device, "new scene");
  // Robust traversal closes the cracks between neighbouring triangles, so a
  // ray through a shared edge of a terrain grid never slips through.
  // The context filter is the tie rule's (see TieContext).
  rtcSetSceneFlags(impl_->scene, static_cast<RTCSceneFlags>(RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION));
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);

  if (!mesh.faces.empty()) {
    RTCGeometry geometry = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    check_device(impl_->device, "new geometry");
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), n));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), mesh.faces.size()));
    if (!vb || !ib) {
      rtcReleaseGeometry(geometry);
      check_device(impl_->device, "geometry buffers");
      throw Error("Embree: cannot allocate geometry buffers");
    }
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d local = mesh.vertices[i] - impl_->centre;
      vb[3 * i + 0] = static_cast<float>(local.x());
      vb[3 * i + 1] = static_cast<float>(local.y());
      vb[3 * i + 2] = static_cast<float>(local.z());
    }
    for (std::size_t i = 0; i < mesh.faces.size(); ++i)
      for (int k = 0; k < 3; ++k) ib[3 * i + k] = static_cast<unsigned>(mesh.faces[i][k]);
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(impl_->scene, geometry);
    rtcReleaseGeometry(geometry);
  }
  rtcCommitScene(impl_->scene);
  check_device(impl_->device, "building the scene");
}

Raycaster::~Raycaster() = default;

std::optional<Hit> Raycaster::cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                   double max_range) const {
  return impl_->intersect(origin, direction, max_range);
}

std::vector<std::optional<Hit>> Raycaster::cast_many(const std::vector<Eigen::Vector3d>& origins,
                                                     const std::vector<Eigen::Vector3d>& directions,
                                                     double max_range) const {
  if (origins.size() != directions.size() && origins.size() != 1)
    throw Error("cast_many: " + std::to_string(origins.size()) + " origins for " +
                std::to_string(directions.size()) + " directions");
  // One ray at a time in input order: the result never depends on a thread
  // schedule, and rtcIntersect1 is as fast as streams for incoherent beams.
  std::vector<std::optional<Hit>> hits;
  hits.reserve(directions.size());
  for (std::size_t i = 0; i < directions.size(); ++i)
    hits.push_back(impl_->intersect(origins.size() == 1 ? origins[0] : origins[i], directions[i], max_range));
  return hits;
}

}  // namespace auvsurvey::sim
