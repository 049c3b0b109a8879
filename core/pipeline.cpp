#include "pipeline.h"

#include "errors.h"
#include "topology.h"

namespace aq {

using Clock = std::chrono::steady_clock;

Pipeline::Pipeline(ProgressCallback progress) : progress_(std::move(progress)) {}

void Pipeline::progress(const std::string& stage, double fraction) {
  if (progress_ && !progress_(stage, fraction)) throw CancelledError();
}

void Pipeline::load(const std::vector<uint8_t>& bytes, MeshFormat format, const std::string& name,
                    const ResourceResolver& resolver, const LoadLimits& limits,
                    const CleanOptions& clean_options) {
  name_ = name;
  stats_ = Statistics();
  const auto start = Clock::now();
  progress("load", 0.0);
  LoadInfo info;
  const TriangleMesh soup = readMesh(bytes, format, name, resolver, &info, limits);
  stats_.timings_ms["load"] = elapsedMs(start);
  progress("load", 1.0);
  finishLoad(soup, clean_options);
}

void Pipeline::loadFile(const std::string& path, const LoadLimits& limits,
                        const CleanOptions& clean_options) {
  name_ = path;
  stats_ = Statistics();
  const auto start = Clock::now();
  progress("load", 0.0);
  const TriangleMesh soup = readMeshFile(path, nullptr, limits);
  stats_.timings_ms["load"] = elapsedMs(start);
  progress("load", 1.0);
  finishLoad(soup, clean_options);
}

void Pipeline::loadSoup(const TriangleMesh& soup, const std::string& name,
                        const CleanOptions& clean_options) {
  name_ = name;
  stats_ = Statistics();
  stats_.timings_ms["load"] = 0.0;
  finishLoad(soup, clean_options);
}

void Pipeline::finishLoad(const TriangleMesh& soup, const CleanOptions& clean_options) {
  const auto start = Clock::now();
  progress("clean", 0.0);
  stats_.input.raw_vertices = soup.numVertices();
  stats_.input.raw_faces = soup.numFaces();
  try {
    mesh_ = clean(soup, &stats_.input.repairs, clean_options);
  } catch (const InvalidInputError& e) {
    mesh_ = TriangleMesh();
    throw InvalidInputError(name_ + ": " + e.what());
  }
  stats_.input.vertices = mesh_.numVertices();
  stats_.input.faces = mesh_.numFaces();
  stats_.input.components = stats_.input.repairs.components;
  stats_.input.boundary_loops = stats_.input.repairs.boundary_loops;
  stats_.input.euler_characteristic = eulerCharacteristic(toPolygonMesh(mesh_));

  // Normalize: every threshold downstream is relative to the unit diagonal.
  const BoundingBox box = boundingBox(mesh_.positions);
  center_ = box.center();
  scale_ = box.diagonal();
  normalized_ = mesh_;
  for (Vec3& p : normalized_.positions) p = (p - center_) / scale_;
  result_ = PolygonMesh();
  topology_.reset();
  curvature_ = PrincipalCurvature();
  field_ = CrossField();
  stats_.timings_ms["clean"] = elapsedMs(start);
  progress("clean", 1.0);
}

void Pipeline::remesh(const RemeshOptions& options) {
  if (!loaded()) throw InvalidInputError("no mesh loaded");
  const auto start = Clock::now();
  stats_.mode = options.mode == RemeshMode::Uniform ? "uniform" : "anisotropic";
  stats_.output.target_vertices = options.target_vertices;
  computeField(options);
  // Remeshing stages slot in here; until they exist the result is the repaired input.
  result_ = toPolygonMesh(mesh_);
  fillOutputStatistics();
  stats_.output.target_reached = false;
  stats_.output.note = "remeshing stages not available: output is the repaired input";
  double total = elapsedMs(start);
  for (const char* s : {"load", "clean"}) total += stats_.timings_ms[s];
  stats_.timings_ms["total"] = total;
  stats_.peak_memory_mb = peakMemoryMb();
}

std::vector<PolylineGroup> Pipeline::linePolylines() const { return {}; }

void Pipeline::computeField(const RemeshOptions& options) {
  auto start = Clock::now();
  progress("curvature", 0.0);
  if (!topology_) topology_.emplace(normalized_);
  curvature_ = computeCurvature(normalized_, *topology_, options.curvature);
  stats_.timings_ms["curvature"] = elapsedMs(start);
  progress("curvature", 1.0);
  start = Clock::now();
  progress("cross_field", 0.0);
  field_ = computeCrossField(normalized_, *topology_, curvature_, options.field);
  stats_.singularities = static_cast<int>(field_.singularities.size());
  stats_.singularity_indices.clear();
  for (const FieldSingularity& s : field_.singularities)
    stats_.singularity_indices.push_back(s.index());
  stats_.timings_ms["cross_field"] = elapsedMs(start);
  progress("cross_field", 1.0);
}

const Topology& Pipeline::topology() const {
  if (!topology_) throw InvalidInputError("no topology: call remesh() first");
  return *topology_;
}

std::vector<PolylineGroup> Pipeline::fieldPolylines() const {
  if (field_.directions.empty() || !topology_) return {};
  // Segments centred at each vertex, 0.4 × the mean edge length long.
  double length = 0.0;
  for (int e = 0; e < topology_->numEdges(); ++e) {
    const int h = topology_->edgeHalfedge(e);
    length += (normalized_.positions[topology_->from(h)] - normalized_.positions[topology_->to(h)])
                  .norm();
  }
  length = topology_->numEdges() > 0 ? 0.4 * length / topology_->numEdges() : 0.0;
  PolylineGroup d1{"field_d1", {}}, d2{"field_d2", {}};
  for (int v = 0; v < normalized_.numVertices(); ++v) {
    if (topology_->vertexHalfedge(v) < 0) continue;  // isolated: no field
    const Vec3& p = normalized_.positions[v];
    const Vec3 a = 0.5 * length * field_.directions[v];
    const Vec3 b = 0.5 * length * field_.normals[v].cross(field_.directions[v]);
    d1.polylines.push_back({denormalize(p - a), denormalize(p + a)});
    d2.polylines.push_back({denormalize(p - b), denormalize(p + b)});
  }
  return {d1, d2};
}

void Pipeline::fillOutputStatistics() {
  auto& out = stats_.output;
  out.vertices = result_.numVertices();
  out.faces = result_.numFaces();
  out.quads = out.triangles = out.other_polygons = 0;
  for (int f = 0; f < result_.numFaces(); ++f) {
    const int n = result_.faceSize(f);
    if (n == 4) ++out.quads;
    else if (n == 3) ++out.triangles;
    else ++out.other_polygons;
  }
  const PolygonMeshCheck check = checkPolygonMesh(result_);
  out.boundary_edges = check.boundary_edges;
  out.nonmanifold_edges = check.nonmanifold_edges;
  out.components = check.components;
  out.boundary_loops = check.boundary_loops;
  out.euler_characteristic = check.euler_characteristic;
}

}  // namespace aq
