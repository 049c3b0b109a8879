#include "pipeline.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <utility>

#include "errors.h"
#include "quad_pairing.h"
#include "quad_split.h"
#include "short_edges.h"
#include "spacing_search.h"
#include "topology.h"

namespace aq {

using Clock = std::chrono::steady_clock;

Pipeline::Pipeline(ProgressCallback progress) : progress_(std::move(progress)) {}

namespace {

// A value built once per load: natively it may be started ahead on a second
// thread (startAhead), and takeOrBuild joins that task or builds it here.
template <typename T, typename Make>
void startAhead(const std::optional<T>& value, std::future<T>& task, Make&& make) {
#ifndef __EMSCRIPTEN__
  if (!value && !task.valid()) task = std::async(std::launch::async, std::forward<Make>(make));
#else
  (void)value, (void)task, (void)make;
#endif
}

template <typename T, typename Make>
const T& takeOrBuild(std::optional<T>& value, std::future<T>& task, Make&& make) {
  if (!value) {
    if (task.valid())
      value.emplace(task.get());
    else
      value.emplace(make());
  }
  return *value;
}

}  // namespace

double estimatePeakMemoryMb(size_t triangles, int target_vertices) {
  // Fitted above VmHWM of whole runs (Release, x86-64). The working mesh
  // dominates: inputs coarser than the dense spacing are refined to about
  // 50 000–180 000 triangles (RemeshOptions::working_max_faces, with the
  // bisection's overshoot), finer ones are used as they are; the cell repair
  // adds its arrangements on the parts that need it. Measured on the 21 real
  // models at 1000–4000 vertices: 30–230 MB, at most ~1.9 KB per working
  // triangle (the 40k-triangle boot at 4000 vertices: 114k working
  // triangles, 230 MB); the 1M-triangle torus: 876 MB. Large targets refine
  // further (~5 KB per target vertex).
  constexpr double kBase = 16.0, kPerTriangle = 2.0e-3, kMinTriangles = 100000,
                   kPerTargetVertex = 6e-3;
  return kBase + kPerTriangle * std::max(static_cast<double>(triangles), kMinTriangles) +
         kPerTargetVertex * std::max(target_vertices, 0);
}

void checkMemoryLimit(size_t triangles, int target_vertices, const LoadLimits& limits,
                      const std::string& name) {
  const double needed = estimatePeakMemoryMb(triangles, target_vertices);
  if (needed > static_cast<double>(limits.max_memory_mb))
    throw ResourceLimitError(
        name + ": " + std::to_string(triangles) + " triangles" +
        (target_vertices > 0 ? " at " + std::to_string(target_vertices) + " target vertices" : "") +
        " need about " + std::to_string(static_cast<long long>(std::ceil(needed))) +
        " MB, more than the limit of " + std::to_string(limits.max_memory_mb) + " MB");
}

void Pipeline::progress(const std::string& stage, double fraction) const {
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
  checkMemoryLimit(soup.triangles.size(), 0, limits, name_);
  stats_.timings_ms["load"] = elapsedMs(start);
  progress("load", 1.0);
  finishLoad(soup, clean_options, info.marked_edges);
}

void Pipeline::loadFile(const std::string& path, const LoadLimits& limits,
                        const CleanOptions& clean_options) {
  name_ = path;
  stats_ = Statistics();
  const auto start = Clock::now();
  progress("load", 0.0);
  LoadInfo info;
  const TriangleMesh soup = readMeshFile(path, &info, limits);
  checkMemoryLimit(soup.triangles.size(), 0, limits, name_);
  stats_.timings_ms["load"] = elapsedMs(start);
  progress("load", 1.0);
  finishLoad(soup, clean_options, info.marked_edges);
}

void Pipeline::loadSoup(const TriangleMesh& soup, const std::string& name,
                        const CleanOptions& clean_options) {
  name_ = name;
  stats_ = Statistics();
  stats_.timings_ms["load"] = 0.0;
  finishLoad(soup, clean_options);
}

void Pipeline::finishLoad(const TriangleMesh& soup, const CleanOptions& clean_options,
                          const std::vector<std::array<Vec3, 2>>& marked_edges) {
  const auto start = Clock::now();
  progress("clean", 0.0);
  stats_.input.raw_vertices = soup.numVertices();
  stats_.input.raw_faces = soup.numFaces();
  if (star_index_task_.valid()) star_index_task_.wait();  // it reads working_topology_
  star_index_task_ = std::future<StarIndex>();
  star_index_.reset();
  builder_.reset();
  working_ = WorkingMesh();
  working_topology_.reset();
  working_spacing_ = working_field_scale_ = 0;
  topology_.reset();
  creases_ = Creases();
  working_crease_edges_.clear();
  creases_detected_ = false;
  Topology topology;
  try {
    mesh_ = clean(soup, &stats_.input.repairs, clean_options, &topology);
  } catch (const InvalidInputError& e) {
    mesh_ = TriangleMesh();
    throw InvalidInputError(name_ + ": " + e.what());
  }
  stats_.input.vertices = mesh_.numVertices();
  stats_.input.faces = mesh_.numFaces();
  stats_.input.components = stats_.input.repairs.components;
  stats_.input.boundary_loops = stats_.input.repairs.boundary_loops;
  // clean() leaves no unreferenced vertex: V − E + F of its topology.
  stats_.input.euler_characteristic =
      topology.numVertices() - topology.numEdges() + topology.numFaces();

  if (input_tree_task_.valid()) input_tree_task_.wait();  // it reads normalized_
  input_tree_task_ = std::future<AabbTree>();
  // Normalize: every threshold downstream is relative to the unit diagonal.
  const BoundingBox box = boundingBox(mesh_.positions);
  center_ = box.center();
  scale_ = box.diagonal();
  // The file's sharp edges on the cleaned mesh: their ends are where the
  // welding put them (within its tolerance).
  marked_edges_ =
      edgesAtSegments(mesh_, topology, marked_edges, 2 * clean_options.weld_tolerance * scale_);
  stats_.input.marked_edges =
      static_cast<int>(std::count(marked_edges_.begin(), marked_edges_.end(), 1));
  normalized_ = mesh_;
  for (Vec3& p : normalized_.positions) p = (p - center_) / scale_;
  result_ = PolygonMesh();
  repaired_faces_.clear();
  topology_.emplace(std::move(topology));  // normalizing moves no vertex between faces
  curvature_ = PrincipalCurvature();
  field_ = CrossField();
  input_tree_.reset();
  graph_ = LineGraph();
  graph_mesh_ = nullptr;
  graph_topology_ = nullptr;
  graph_input_face_.clear();
  kept_lines_.clear();
  forgetEliminations();
  quality_ = QualityReport();
  stats_.timings_ms["clean"] = elapsedMs(start);
  progress("clean", 1.0);
}

void Pipeline::remesh(const RemeshOptions& options) { remesh(options, true); }

void Pipeline::remesh(const RemeshOptions& options, bool with_metrics) {
  if (!loaded()) throw InvalidInputError("no mesh loaded");
  checkMemoryLimit(normalized_.triangles.size(), options.target_vertices, options.limits, name_);
  const auto start = Clock::now();
  stats_.mode = options.mode == RemeshMode::Uniform ? "uniform" : "anisotropic";
  stats_.output.target_vertices = options.target_vertices;
  stats_.timings_ms.erase("retarget");
  options_ = options;
  replacements_.by_edge.clear();
  if (options.mode == RemeshMode::Uniform) {
    forgetEliminations();
    remeshUniform(options);
  } else {
    remeshAnisotropic(options);
  }
  if (with_metrics)
    measure();
  else
    measureMeshOnly();
  double total = elapsedMs(start);
  for (const char* s : {"load", "clean"}) total += stats_.timings_ms[s];
  stats_.timings_ms["total"] = total;
  stats_.peak_memory_mb = peakMemoryMb();
}

namespace {

// The crease curves as polylines of the mesh's positions (closed ones end
// where they start): written out (creasePolylines) and measured (measure).
std::vector<std::vector<Vec3>> curvePolylines(const Creases& creases, const TriangleMesh& mesh) {
  std::vector<std::vector<Vec3>> curves;
  for (const CreaseCurve& c : creases.curves) {
    std::vector<Vec3> poly;
    for (int v : c.vertices) poly.push_back(mesh.positions[v]);
    if (c.closed && !poly.empty()) poly.push_back(poly.front());
    curves.push_back(std::move(poly));
  }
  return curves;
}

}  // namespace

std::vector<PolylineGroup> Pipeline::creasePolylines() const {
  PolylineGroup group{"creases", curvePolylines(creases_, normalized_)};
  for (std::vector<Vec3>& poly : group.polylines)
    for (Vec3& p : poly) p = denormalize(p);
  return {group};
}

std::vector<PolylineGroup> Pipeline::linePolylines() const {
  std::vector<PolylineGroup> groups{
      {"family0_kept", {}}, {"family1_kept", {}}, {"family0_removed", {}}, {"family1_removed", {}}};
  for (size_t l = 0; l < graph_.lines.size(); ++l) {
    const DenseLine& line = graph_.lines[l];
    if (line.family < 0 || line.points.size() < 2) continue;  // boundary loops: the mesh border
    const bool kept = l >= kept_lines_.size() || kept_lines_[l];
    std::vector<Vec3> poly;
    poly.reserve(line.points.size() + 1);
    for (const LinePoint& p : line.points) poly.push_back(denormalize(p.position));
    if (line.closed) poly.push_back(poly.front());
    groups[(kept ? 0 : 2) + (line.family == 1 ? 1 : 0)].polylines.push_back(std::move(poly));
  }
  return groups;
}

bool Pipeline::sameTopologyAsInput(const PolygonMeshCheck& c) const {
  return c.valid() && c.faces > 0 && c.euler_characteristic == stats_.input.euler_characteristic &&
         c.components == stats_.input.components && c.boundary_loops == stats_.input.boundary_loops;
}

int denseBucket(int target_vertices) {
  int bucket = 512;
  while (bucket < target_vertices && bucket < (1 << 28)) bucket *= 2;
  return bucket;
}

double Pipeline::normalizedArea() const { return surfaceArea(normalized_); }

Pipeline::Candidate Pipeline::extractCandidate(std::vector<char> keep) const {
  ExtractOptions eo;
  eo.record_cells = true;
  Extraction extraction = extractMesh(graph_, keep, eo);
  return repairCandidate(std::move(extraction), std::move(keep));
}

// A line that ends on a boundary just beside a corner of it, or line ends on
// either side of a slit narrower than the spacing (the truck's panel gaps),
// leave sides of a fraction of a cell: pentagons and sliver triangles. Sides
// shorter than half the output's edge are collapsed where that makes quads
// (short_edges.h). Over the 126 rows of the real meshes: triangles 4644 →
// 4345 anisotropically and 4128 → 3412 uniformly, RMS 0.995x / 0.982x,
// Hausdorff 0.990x / 0.990x, the truck uniformly at 2000 81.7 → 87.8 %
// quads; with creases at 35°, RMS 0.987x and no row under 85 % quads (3
// before). A quarter of the edge gave fewer quads, 0.7 of it a worse
// Hausdorff distance uniformly (BENCHMARKS.md). Vertices on crease lines
// stay where they are.
namespace {
constexpr double kShortSideFactor = 0.5;  // of the output's edge
}  // namespace

// A face with the surface farther than this many output edges from it (a
// horn, an ear or a fin that no kept line reaches) is repaired, and the
// repairs stay within kPatchDeviation output edges of the surface while
// they are coarsened (a spike in a repaired cell keeps its tip). Over the
// 126 rows of the shared models (BENCHMARKS.md, session 18), RMS 0.95x
// anisotropically and 0.91x uniformly, Hausdorff 0.86x / 0.74x, 5 % / 12 %
// more irregular vertices; at 0.5 edges 0.93x / 0.86x and 0.79x / 0.63x, but
// 14 % / 31 % more irregular vertices and 2.6 s at 2000 vertices; at 1.0,
// 0.97x / 0.94x, 0.91x / 0.84x. A rotated copy of spot (0.7 rad) had 2.7x
// the RMS of the original uniformly (a horn cut off), 1.2x now.
namespace {
constexpr double kRaisedFaceHeight = 0.75;
constexpr double kPatchDeviation = 0.5;
}  // namespace

void Pipeline::collapseShortCellSides(Extraction* extraction) const {
  PolygonMesh& mesh = extraction->mesh;
  std::vector<char> pinned(mesh.numVertices(), 0);
  for (int v = 0; v < mesh.numVertices() && v < static_cast<int>(extraction->vertex_node.size());
       ++v) {
    const int node = extraction->vertex_node[v];
    if (node < 0) continue;
    for (int l : graph_.nodes[node].lines)
      if (l >= 0 && graph_.lines[l].crease) pinned[v] = 1;
  }
  ShortEdgeOptions options;
  options.max_length = kShortSideFactor * repair_edge_;
  std::vector<int> vertex_map;
  if (collapseShortEdges(&mesh, &extraction->repaired, options, pinned, &vertex_map) == 0) return;
  std::vector<int> vertex_node(mesh.numVertices(), -1);
  for (size_t v = 0; v < vertex_map.size() && v < extraction->vertex_node.size(); ++v)
    if (vertex_map[v] >= 0) vertex_node[vertex_map[v]] = extraction->vertex_node[v];
  extraction->vertex_node = std::move(vertex_node);
}

Pipeline::Candidate Pipeline::repairCandidate(Extraction extraction, std::vector<char> keep) const {
  Candidate c;
  c.extraction = std::move(extraction);
  CellRepairOptions ro = options_.repair;
  if (ro.target_edge <= 0) ro.target_edge = repair_edge_;
  if (ro.max_height <= 0) ro.max_height = kRaisedFaceHeight * ro.target_edge;
  if (!std::isfinite(ro.max_deviation)) ro.max_deviation = kPatchDeviation * ro.target_edge;
  const CellRepairReport repair =
      repairCells(graph_, *graph_mesh_, *graph_topology_, cell_defects_, &c.extraction, ro);
  c.repaired_cells = repair.repaired_cells;
  c.repaired_area = repair.repaired_area;
  c.repair_work = repair.work;
  c.extraction.cells = CellComplex();  // only the repair needs it
  if (repair.failed_components > 0)
    c.replaced = replaceFailedComponents(normalized_, *topology_, graph_, graph_input_face_,
                                         &c.extraction, ro.target_edge, &replacements_);
  c.extraction.repaired.resize(c.extraction.mesh.numFaces(), 0);
  collapseShortCellSides(&c.extraction);
  // Odd cells side by side (a pentagon with a T-vertex beside a triangle at
  // a hole) cut into quads together: over the 126 rows of the real meshes,
  // 2 % fewer triangles, the same vertices.
  joinOddPolygons(&c.extraction.mesh, &c.extraction.repaired);
  cutPolygonsIntoQuads(&c.extraction.mesh, &c.extraction.repaired);
  // The triangles the repair's pairing left (a few per patch) join in pairs
  // across their patch: measured over the 126 rows of the real meshes, the
  // truck 57–82 → 83–92 % quads, the tray 79–95 → 97–99 %, the boot 87–96 →
  // 96–100 %, the same RMS overall (BENCHMARKS.md, session 6).
  if (c.repaired_cells > 0 || c.replaced > 0)
    c.extraction.mesh = makePureQuads(c.extraction.mesh, &c.extraction.repaired, {}, true);
  c.vertices = budgetCount(c.extraction.mesh);
  c.valid = sameTopologyAsInput(checkPolygonMesh(c.extraction.mesh));
  c.removed = keep.empty() ? 0 : static_cast<int>(std::count(keep.begin(), keep.end(), 0));
  c.keep = std::move(keep);
  return c;
}

void Pipeline::installGraph(DenseLines&& dense) {
  InstalledGraph installed{std::move(dense.graph),      dense.mesh, dense.topology,
                           std::move(dense.input_face), {},         {}};
  ExtractOptions eo;
  eo.record_cells = true;
  installed.dense_extraction = extractMesh(installed.graph, {}, eo);
  installed.defects = findCellDefects(installed.graph, *installed.mesh, *installed.topology,
                                      installed.dense_extraction);
  restoreGraph(std::move(installed));
}

Pipeline::InstalledGraph Pipeline::takeGraph() {
  return {std::move(graph_),
          graph_mesh_,
          graph_topology_,
          std::move(graph_input_face_),
          std::move(dense_extraction_),
          std::move(cell_defects_)};
}

void Pipeline::restoreGraph(InstalledGraph&& installed) {
  graph_ = std::move(installed.graph);
  graph_mesh_ = installed.mesh;
  graph_topology_ = installed.topology;
  graph_input_face_ = std::move(installed.input_face);
  dense_extraction_ = std::move(installed.dense_extraction);
  cell_defects_ = std::move(installed.defects);
  stats_.dense.lines = graph_.numInteriorLines();
  stats_.dense.pieces =
      static_cast<int>(std::count_if(graph_.lines.begin(), graph_.lines.end(),
                                     [](const DenseLine& line) { return line.removable; }));
  stats_.dense.nodes = static_cast<int>(graph_.nodes.size());
}

namespace {

// A result within this share of the vertex target has reached it
// (output.target_reached, the issue's ±5 %).
constexpr double kTargetTolerance = 0.05;

// Whether candidate a answers the vertex target better than b: the input's
// topology first, then the count within 5 % of the target (the truck at
// 4000 in uniform mode took a try 19 % over it for one part fewer left as
// its own triangles), the nearer count where neither is, then fewer parts
// left as input triangles (the worst of the output), then the count, then
// fewer repaired cells.
template <typename C>
bool betterCandidate(const C& a, const C& b, int target) {
  if (a.valid != b.valid) return a.valid;
  const int da = std::abs(a.vertices - target), db = std::abs(b.vertices - target);
  const bool near_a = da <= kTargetTolerance * target, near_b = db <= kTargetTolerance * target;
  if (near_a != near_b) return near_a;
  if (!near_a && da != db) return da < db;  // both far: the nearer
  if (a.replaced != b.replaced) return a.replaced < b.replaced;
  if (da != db) return da < db;
  return a.repaired_cells < b.repaired_cells;
}

// The uniform search's spacings, relative to the one of the target's area.
// The upper bound leaves room for a fixed part of most of the target: the
// truck at 1000 (60 parts, 150 boundary loops) holds about 1040 vertices
// whatever the spacing, and at 4x has 1228 (1563 at the old bound of 2x).
constexpr double kMinUniformSpacing = 0.5, kMaxUniformSpacing = 4.0;
// The uniform search stops within this share of the target (the budget's
// tolerance is 5 %): every further try costs a parameterization.
constexpr double kUniformSearchTolerance = 0.04;

// From this many tries on, the uniform search also takes a count within the
// budget's tolerance (5 %): where the count jumps with the spacing (crease
// lines that snap or do not, repairs that come and go) a fourth try rarely
// lands nearer. With creases at 35° the x-end idler at 2000 took 4 tries for
// 2054 vertices (3 now, 2081); without creases only the truck at 2000 takes
// 4 (none of its first three is within 5 %).
constexpr int kUniformTriesBeforeTolerance = 3;

// A try that lost a part and whose count is below the last try's density by
// more than this share of the target is stepped past: the next spacing is
// kUniformFailureStep on, the way the search was going.
constexpr double kUniformFailureShare = 0.1;
constexpr double kUniformFailureStep = 1.03;

// The pure quads' error is compared on this many samples per side (the
// reported metrics take 20000): two structures of the same budget differ by
// 5-35 % where the choice matters.
constexpr int kChoiceSamples = 4000;

}  // namespace

Pipeline::UniformSearch Pipeline::searchUniformSpacing(DenseLineBuilder& builder,
                                                       const RemeshOptions& options,
                                                       double spacing0, int target,
                                                       double progress_from, double progress_to) {
  UniformSearch search;
  bool have_best = false;
  auto report = [&](const char* stage, double fraction) {
    progress(stage, progress_from + (progress_to - progress_from) * fraction);
  };
  // The curl correction makes the lines denser in places: the search starts
  // where its mean density predicts the target (the first try's count over
  // the target was 1.04-1.40 on the real meshes at 2000, and the density
  // predicts it within 1 % on most of them; holes and repairs add more).
  double spacing = options.spacing > 0 ? spacing0 : spacing0 * std::sqrt(builder.lineDensity());
  std::vector<SpacingTry> tries;
  int fewest_replaced = std::numeric_limits<int>::max();
  const int max_tries = options.spacing > 0 ? 1 : 8;
  for (int it = 0; it < max_tries; ++it) {
    report("parameterization", static_cast<double>(it) / max_tries);
    DenseLines dense = builder.build(spacing);
    search.ms_param += dense.parameterization_ms;
    search.ms_trace += dense.tracing_ms;
    report("tracing", static_cast<double>(it + 1) / max_tries);
    const auto t = Clock::now();
    // The candidate reads the graph's members: install this one. Its repairs and the parts
    // left as their own triangles take this try's spacing: with the first one the truck's
    // five such parts kept ~1000 vertices whatever the lines' spacing, and no try came
    // within 20 % of 2000.
    installGraph(std::move(dense));
    repair_edge_ = spacing;
    Candidate c = repairCandidate(dense_extraction_, {});
    search.ms_extract += elapsedMs(t);
    const int v = c.vertices, c_replaced = c.replaced;
    if (!have_best || betterCandidate(c, search.best, target)) {
      search.best = std::move(c);
      search.graph = takeGraph();  // the next try installs its own
      search.spacing = spacing;
      have_best = true;
    }
    report("extraction", static_cast<double>(it + 1) / max_tries);
    const double tolerance =
        it + 1 >= kUniformTriesBeforeTolerance ? kTargetTolerance : kUniformSearchTolerance;
    if (search.best.valid && std::abs(search.best.vertices - target) <= tolerance * target) break;
    // A try that lost a part the tries before it kept (no line set closed it
    // at this spacing) and whose count falls far below what the last try's
    // density predicts says nothing of the lines' count: the search steps
    // past it the way it was going. Counted, it held the search on the near
    // side (the x-end idler at 1000 in pure quads: its only part replaced at
    // 0.0585, 456 vertices for about 1000, then five tries between 1140 and
    // 1069 vertices, 10 s). Parts that fail at every spacing (regr01's 40
    // boards) hold a count of their own, above the prediction: counted.
    if (!tries.empty() && c_replaced > fewest_replaced) {
      const SpacingTry& last = tries.back();
      const double predicted = last.vertices * std::pow(last.spacing / spacing, 2);
      if (predicted - v > kUniformFailureShare * target) {
        spacing *= spacing > last.spacing ? kUniformFailureStep : 1 / kUniformFailureStep;
        continue;
      }
    }
    fewest_replaced = std::min(fewest_replaced, c_replaced);
    tries.push_back({spacing, v});
    spacing = nextUniformSpacing(tries, target, kMinUniformSpacing * spacing0,
                                 kMaxUniformSpacing * spacing0);
    if (spacing <= 0) break;  // it would repeat a try (at the search's bound, say)
  }
  return search;
}

PolygonMesh Pipeline::pureQuadsOnInput(const PolygonMesh& mesh, std::vector<char>* flags) {
  QuadSplitOptions split;
  split.surface = &normalized_;
  split.surface_tree = &inputTree();
  return makePureQuads(mesh, flags, split);
}

double Pipeline::pureQuadError(Candidate* candidate) {
  if (candidate->pure_quad_error >= 0) return candidate->pure_quad_error;
  candidate->pure_quad_flags = candidate->extraction.repaired;
  candidate->pure_quad_flags.resize(candidate->extraction.mesh.numFaces(), 0);
  candidate->pure_quads = pureQuadsOnInput(candidate->extraction.mesh, &candidate->pure_quad_flags);
  DistanceOptions distance;
  distance.samples_per_side = kChoiceSamples;
  candidate->pure_quad_error =
      measureDistance(normalized_, inputTree(), candidate->pure_quads, distance).rms;
  return candidate->pure_quad_error;
}

bool Pipeline::betterPureQuads(Candidate* a, Candidate* b, int target) {
  auto rank = [target](const Candidate& c) {
    const bool near = std::abs(c.vertices - target) <= kTargetTolerance * target;
    return std::make_tuple(!c.valid, !near, c.replaced);
  };
  if (rank(*a) != rank(*b)) return rank(*a) < rank(*b);
  if (!a->valid) return false;  // neither valid: the input's triangles either way (setResult)
  return pureQuadError(a) < pureQuadError(b);
}

void Pipeline::remeshUniform(const RemeshOptions& options) {
  const int target = std::max(options.target_vertices, 4);
  const double area = normalizedArea();
  // A quad mesh of spacing s has about area / s² vertices.
  const double spacing0 = options.spacing > 0 ? options.spacing : std::sqrt(area / target);
  // The working mesh resolves the search's finer spacings (finer ones still
  // multiply the frequency); it and the field's scale are rounded down to a
  // power of √2, so that nearby targets share them and the result changes
  // smoothly with the target.
  auto rounded = [](double x) { return std::pow(2.0, std::floor(2.0 * std::log2(x)) / 2.0); };
  computeField(options, rounded(0.7 * spacing0), rounded(options.field_scale * spacing0),
               rounded(spacing0));
  // Pure quads: the lines as solved, and the lines of a solve at twice the
  // spacing with its frequency doubled (DenseLinesOptions::min_multiplier),
  // whose cells are nearly all quads already; each searched for the target
  // on its own, and the one whose pure quads lie nearer the input kept. The
  // doubled lines spend few midpoints on odd faces (the bunny at 1000: RMS
  // 1.20 -> 1.06 x the quad-dominant mesh's) but cannot follow features
  // between one and two spacings (the plate with holes at 1000: 0.93 ->
  // 1.36 x): neither alone is within 10 % everywhere (BENCHMARKS.md,
  // session 28).
  const bool both = options.quads_only;
  UniformSearch search =
      searchUniformSpacing(*builder_, options, spacing0, target, 0.0, both ? 0.5 : 1.0);
  double ms_param = search.ms_param, ms_trace = search.ms_trace, ms_extract = search.ms_extract;
  if (both) {
    DenseLinesOptions doubled_options = denseOptions(1.0);
    doubled_options.min_multiplier = 2;
    auto doubled = std::make_unique<DenseLineBuilder>(working_.mesh, *working_topology_, field_,
                                                      doubled_options, &working_.face_origin);
    UniformSearch other = searchUniformSpacing(*doubled, options, spacing0, target, 0.5, 1.0);
    ms_param += other.ms_param;
    ms_trace += other.ms_trace;
    ms_extract += other.ms_extract;
    if (betterPureQuads(&other.best, &search.best, target)) {
      search = std::move(other);
      builder_ = std::move(doubled);  // the kept graph lies on its meshes
    }
  }
  startInputTree();  // the metrics need it
  stats_.timings_ms.erase("elimination");
  progress("parameterization", 1.0);
  progress("tracing", 1.0);
  progress("extraction", 1.0);
  stats_.timings_ms["parameterization"] = ms_param;
  stats_.timings_ms["tracing"] = ms_trace;
  stats_.timings_ms["extraction"] = ms_extract;
  restoreGraph(std::move(search.graph));
  repair_edge_ = search.spacing;
  stats_.dense.spacing = search.spacing;
  setResult(std::move(search.best), options.spacing > 0 ? 0 : target);
}

// A removal may not open a gap wider than kMaxAnisotropicGap spacings of a
// uniform mesh of the bucket's size (the sequence must not depend on the
// target inside a bucket). Without it a low budget could starve a whole
// part: teapot at 500 vertices lost most of its body (RMS 0.052, now 0.003).
// Measured on the seven real models at 500…4000 vertices: 6 improved every row
// below 2048 vertices (RMS vs uniform: fandisk@500 1.29 -> 0.79, spot@500
// 1.48 -> 1.06, suzanne@1000 1.93 -> 1.37) and changed none above; 3–5 missed
// low targets (the bound is relative to the bucket, ≥ 2048 vertices).
constexpr double kMaxAnisotropicGap = 6.0;

// A cell that holds a hole or handle smaller than the spacing (to be
// repaired) may join its neighbours up to this many cells of a uniform mesh
// of the bucket's size. Before, it never joined, and the dense lines beside
// every such hole stayed to the end: the genus-23 tray kept 2474 vertices
// for a target of 2000 (1228 for 1000) with 29 % of its area repaired.
// Measured on the tray at 1000 / 2000 / 4000 for 1, 4, 8 and 16 cells: 4
// reaches every target (1022, 2020, 4022) with the lowest RMS (0.00141 →
// 0.00095 at 1000, 0.00104 → 0.00062 at 2000) and 5 % of its area repaired.
constexpr double kMaxBadCellArea = 4.0;

void Pipeline::remeshAnisotropic(const RemeshOptions& options) {
  const int target = std::max(options.target_vertices, 4);
  // The elimination needs room to choose: dense lines with several times the
  // target's vertices (a quad grid of spacing s has about area / s² vertices).
  // The dense spacing depends on the target's power-of-two bucket only, so a
  // retarget within the bucket gives exactly the mesh of a fresh run.
  const double kDenseFactor = std::max(options.dense_factor, 1.0);
  const double area = normalizedArea();
  const int bucket = denseBucket(target);
  const double output_spacing = std::sqrt(area / bucket);  // of a uniform mesh of the bucket's size
  const double automatic_spacing = std::sqrt(area / (kDenseFactor * bucket));
  double spacing = options.spacing > 0 ? options.spacing : automatic_spacing;
  // The field between the dense lines' scale and the output's (their
  // geometric mean): the elimination chooses among the dense lines by how
  // they follow the curvature, so they must follow it finer than the output
  // spacing, and the finer the field the more singularities. Against ℓ = the
  // output spacing, over the 21 shared models at 1000-4000 vertices: RMS
  // 0.958x, Hausdorff 0.945x, 8 % more irregular vertices; ℓ = the dense
  // spacing: 0.941x, 0.953x, 17 % (BENCHMARKS.md, session 11). The uniform
  // mode keeps ℓ = its spacing: ℓ / 2 was 1.03x worse there.
  // Creases are snapped over the output's spacing, not the dense lines': two
  // parallel creases closer than an output edge cannot both be output lines,
  // and crease lines are removed last. Over the dense spacing the
  // crease lines alone held more than the target on the printer parts (the
  // x-end idler: 1965 vertices at 1000, 3177 at 2000; 10 of 63 rows of the
  // shared models missed their target with creases at 35°, 2 now).
  computeField(options, spacing,
               options.field_scale * std::sqrt(automatic_spacing * output_spacing), output_spacing,
               output_spacing / automatic_spacing);
  repair_edge_ = std::sqrt(area / target);
  double ms_param = 0, ms_trace = 0;
  DenseLines dense;
  for (int attempt = 0; attempt < 3; ++attempt) {
    progress("parameterization", attempt / 3.0);
    dense = builder_->build(spacing);
    ms_param += dense.parameterization_ms;
    ms_trace += dense.tracing_ms;
    // Too few nodes to reach the target by removing lines: go denser (automatic spacing only).
    int vertices = 0;
    for (const LineNode& n : dense.graph.nodes) vertices += n.kind != NodeKind::SingularEnd;
    if (options.spacing > 0 || vertices >= 1.5 * bucket) break;
    spacing *= std::clamp(std::sqrt(std::max(vertices, 1) / (kDenseFactor * bucket)), 0.3, 0.9);
  }
  progress("parameterization", 1.0);
  progress("tracing", 1.0);
  stats_.timings_ms["parameterization"] = ms_param;
  stats_.timings_ms["tracing"] = ms_trace;
  stats_.dense.spacing = spacing;
  // Whole lines are too coarse a unit to remove where one winds around a
  // part: the cells between its turns close around the part once it goes,
  // so the cell guard kept it however little it mattered, and the budget
  // went from where the surface needs it (the kitten at 1000 vertices kept
  // the lines of its face and lost those of its ears: RMS 1.34 × the
  // uniform mode's). Pieces of 16 bucket spacings, over the 63 anisotropic
  // rows of the real meshes at 1000-4000 vertices (whole lines; 8, 12, 16,
  // 24, 32): RMS geometric mean 1; 0.954, 0.848, 0.855, 0.885, 0.903 ×, rows
  // worse than uniform 7; 5, 1, 1, 2, 1, quads 96.1; 91.7, 92.7, 93.5, 94.6,
  // 95.1 % without a T-junction cost; with it (EliminationOptions), 16 gives
  // RMS 0.860 ×, 1 row worse than uniform, 94.6 % quads (BENCHMARKS.md,
  // session 22).
  const std::vector<double> piece_lengths = options.quads_only
                                                ? options.quads_only_piece_lengths
                                                : std::vector<double>{options.line_piece_length};
  startInputTree();  // on a second thread during the bad-cell search and the elimination
  // The elimination's cell guard needs the dense cells and which are bad: that search counts
  // in its time (0.3 s on the boot at 2000).
  const auto start = Clock::now();
  progress("elimination", 0.0);
  EliminationOptions eo;
  eo.alpha_n = options.alpha_n;
  eo.alpha_v = options.alpha_v;
  eo.max_aspect = options.max_aspect;
  eo.max_gap = kMaxAnisotropicGap * output_spacing;
  eo.cells = &dense_extraction_.cells;
  eo.bad_cells = &cell_defects_.bad;
  eo.max_bad_area = kMaxBadCellArea * area / bucket;
  eo.bulge_cost = options.bulge_cost;
  const int runs = std::max<int>(static_cast<int>(piece_lengths.size()), 1);
  eliminations_.assign(runs, Elimination());
  for (int run = 0; run < runs; ++run) {
    DenseLines lines;
    if (run + 1 < runs)
      lines = dense;  // the next run cuts the same lines
    else
      lines = std::move(dense);
    const double length = run < static_cast<int>(piece_lengths.size()) ? piece_lengths[run] : 0;
    if (length > 0) cutLinesIntoPieces(&lines.graph, length * output_spacing);
    installGraph(std::move(lines));  // eo's cells and bad cells are its
    sequence_ = eliminateLines(
        graph_, eo, [this, run, runs](double f) { progress("elimination", (run + f) / runs); });
    if (run + 1 < runs) eliminations_[run] = {takeGraph(), std::move(sequence_)};
  }
  installed_elimination_ = runs - 1;
  progress("elimination", 1.0);
  stats_.timings_ms["elimination"] = elapsedMs(start);
  extractForTarget(target);
}

// Repairs of large regions (a budget far below the dense count on a part
// with many holes) cost a good part of a second each: past this many
// working meshes' worth of repaired pieces, a search takes the best it has,
// and the pure quads try no other elimination (the truck at 1000: 3.4
// working meshes in the first, 5 s; 26 s for all three).
constexpr long long kAffordableRepairMeshes = 2;

// Prefixes whose count is within this share of the wanted one are as good
// (the search below stops within it): the fewest T-junctions win.
constexpr double kPrefixWindow = 0.025;

long long Pipeline::affordableRepairWork() const {
  return kAffordableRepairMeshes * std::max(graph_mesh_ ? graph_mesh_->numFaces() : 0, 1);
}

Pipeline::Candidate Pipeline::chooseExtraction(int target, int start) const {
  const EliminationSequence& sequence = sequence_;
  const int nl = static_cast<int>(graph_.lines.size());
  const int last = static_cast<int>(sequence.order.size());
  long long spent = 0;
  const long long affordable_work = affordableRepairWork();
  auto affordable = [&] { return spent < affordable_work; };
  // Each candidate is an extraction with its repairs (up to half a second on
  // a part with many holes): the progress moves, and a cancel is seen, after each.
  auto extract = [&](std::vector<char> keep) {
    Candidate c = extractCandidate(std::move(keep));
    spent += c.repair_work;
    ++extraction_candidates_;
    extraction_work_ += c.repair_work;
    progress("extraction", extraction_candidates_ / (extraction_candidates_ + 4.0));
    return c;
  };
  // A prefix tried once is not extracted again (the search and the
  // refinement meet at the same prefixes).
  std::map<int, Candidate> tried;
  auto tryPrefix = [&](int prefix) {
    auto it = tried.find(prefix);
    if (it == tried.end()) it = tried.emplace(prefix, extract(sequence.keepMask(prefix, nl))).first;
    return it->second;
  };
  // 1. The prefix whose count is nearest the target. The sequence's counts
  //    are exact for the lines' own mesh (the cell guard), but the repairs
  //    add the vertices of their patches and of the parts left as their own
  //    triangles (both set by the target's edge, not by the prefix), and
  //    --quads-only multiplies the count by its midpoints. The first
  //    correction takes that model from the first try, the second the secant
  //    through both (halfway where the corrected prefix is worse).
  //    Of the prefixes within kPrefixWindow of the count, the one with the
  //    fewest T-junctions (pieces of cut lines gone beside kept ones), the
  //    nearest of those: a line half removed at the end of the budget leaves
  //    two (a torus's grid came back with 6 irregular vertices at 600).
  auto prefixFor = [&](double count) {
    int p = 0;
    while (p < last && sequence.vertex_count[p + 1] >= count) ++p;
    if (p < last &&
        std::abs(sequence.vertex_count[p + 1] - count) < std::abs(sequence.vertex_count[p] - count))
      ++p;
    if (sequence.t_junctions.size() != sequence.vertex_count.size()) return p;
    const double window = kPrefixWindow * count;
    int best = p;
    auto better = [&](int q) {
      const int tq = sequence.t_junctions[q], tb = sequence.t_junctions[best];
      return tq != tb ? tq < tb
                      : std::abs(sequence.vertex_count[q] - count) <
                            std::abs(sequence.vertex_count[best] - count);
    };
    for (int q = p; q >= 0 && sequence.vertex_count[q] <= count + window; --q)
      if (better(q)) best = q;
    for (int q = p; q <= last && sequence.vertex_count[q] >= count - window; ++q)
      if (better(q)) best = q;
    return best;
  };
  auto linesCountFor = [&](const Candidate& c, int p, int previous_p, int previous_vertices) {
    const double lines = sequence.vertex_count[p];
    if (previous_p >= 0 && sequence.vertex_count[previous_p] != lines) {
      const double slope =
          (c.vertices - previous_vertices) / (lines - sequence.vertex_count[previous_p]);
      if (slope > 0) return lines + (target - c.vertices) / slope;
    }
    const double own = c.extraction.mesh.numVertices();
    const double multiplier = own > 0 ? c.vertices / own : 1.0;
    return target / multiplier - (own - lines);
  };
  // Once valid tries lie on both sides of the target, the next prefix is
  // interpolated between the nearest two (the counts are not linear in the
  // prefix where whole parts are repaired: a 57-part assembly went 2170 →
  // 1860 over 23 prefixes, and the secant through the last two left it at
  // 1865 for 2000).
  int above_p = -1, above_v = 0, below_p = -1, below_v = 0;
  auto bracket = [&](int p, const Candidate& c) {
    if (!c.valid || c.vertices <= 0) return;
    if (c.vertices >= target && (above_p < 0 || c.vertices < above_v))
      above_p = p, above_v = c.vertices;
    if (c.vertices < target && (below_p < 0 || c.vertices > below_v))
      below_p = p, below_v = c.vertices;
  };
  int prefix = start >= 0 ? std::min(start, last) : prefixFor(target);
  Candidate best = tryPrefix(prefix);
  bracket(prefix, best);
  int previous_prefix = -1, previous_vertices = 0;
  bool exhausted = false;
  for (int correction = 0; correction < 3 && best.valid && best.vertices > 0 &&
                           std::abs(best.vertices - target) > 0.025 * target && affordable();
       ++correction) {
    int corrected;
    if (above_p >= 0 && below_p >= 0 && above_v > below_v)
      corrected =
          above_p + static_cast<int>(std::lround((below_p - above_p) * double(above_v - target) /
                                                 double(above_v - below_v)));
    else
      corrected =
          prefixFor(std::max(linesCountFor(best, prefix, previous_prefix, previous_vertices), 1.0));
    if (corrected == prefix || corrected == above_p || corrected == below_p) break;
    Candidate c = tryPrefix(corrected);
    bracket(corrected, c);
    // Every removable line gone and still over: no prefix reaches the
    // target (the repairs hold the excess; extractForTarget coarsens them).
    if (corrected == last && c.valid && c.vertices > target && !betterCandidate(c, best, target)) {
      exhausted = true;
      break;
    }
    if (!betterCandidate(c, best, target)) {
      // Too far (a part no longer closes, or the repairs grow): halfway.
      const int half = (prefix + corrected) / 2;
      if (half == prefix || half == corrected) break;
      c = tryPrefix(half);
      bracket(half, c);
      if (!betterCandidate(c, best, target)) break;
      corrected = half;
    }
    previous_prefix = prefix;
    previous_vertices = best.vertices;
    best = std::move(c);
    prefix = corrected;
  }
  int best_prefix = prefix;
  // 2. Whole lines are long (hundreds of nodes on a CAD part), so one
  //    removal can jump over the budget. From the prefixes just above and
  //    just below the target, remove later lines of the sequence or put back
  //    earlier ones (both in sequence order) whenever that brings the count
  //    closer. The scan is bounded.
  auto refine = [&](Candidate c, int at) {
    int budget = 24;
    const int tolerance = static_cast<int>(kTargetTolerance * target);
    for (const bool remove : {true, false}) {
      const int start_distance = std::abs(c.vertices - target);
      int tries = 0;
      // The sequence's own counts bound what its next lines can change.
      const int reach =
          remove ? sequence.vertex_count[at] - sequence.vertex_count[std::min(at + budget, last)]
                 : sequence.vertex_count[std::max(at - budget, 0)] - sequence.vertex_count[at];
      if (reach < start_distance - tolerance) continue;
      for (int j = remove ? at : at - 1;
           j >= 0 && j < last && budget > 0 && c.valid && affordable(); j += remove ? 1 : -1) {
        if ((remove ? c.vertices <= target : c.vertices >= target) ||
            std::abs(c.vertices - target) <= 0.01 * target)
          break;
        // Hopeless at the rate so far (the truck at 1000: 2-3 vertices a line, 350 over):
        // the rest of the budget would not bring it within 5 %.
        const int needed = std::abs(c.vertices - target) - tolerance;
        if (tries >= 4 && needed > 0 &&
            static_cast<long long>(start_distance - std::abs(c.vertices - target)) * budget <
                static_cast<long long>(needed) * tries)
          break;
        const int line = sequence.order[j];
        if ((c.keep[line] != 0) != remove) continue;
        std::vector<char> keep = c.keep;
        keep[line] = remove ? 0 : 1;
        Candidate t = extract(std::move(keep));
        --budget;
        ++tries;
        if (t.valid && t.replaced <= c.replaced &&
            std::abs(t.vertices - target) < std::abs(c.vertices - target))
          c = std::move(t);
      }
    }
    return c;
  };
  // Refined only where the nearest prefix misses the target by more than
  // a few percent (each try is an extraction with its repairs).
  if (best.valid && !exhausted && std::abs(best.vertices - target) > 0.025 * target &&
      affordable()) {
    const int above_prefix = best.vertices >= target ? prefix : std::max(prefix - 1, 0);
    Candidate above = refine(above_prefix == prefix ? best : tryPrefix(above_prefix), above_prefix);
    if (betterCandidate(above, best, target)) best = std::move(above);
    const int below_prefix = above_prefix + 1;
    if (below_prefix <= last && std::abs(best.vertices - target) > 0.025 * target && affordable()) {
      Candidate below =
          refine(below_prefix == prefix ? best : tryPrefix(below_prefix), below_prefix);
      if (betterCandidate(below, best, target)) best = std::move(below), best_prefix = below_prefix;
    }
  }
  // 3. Not valid even with the repair (a part no line set closes and the
  //    repair could not mend): neighbouring prefixes.
  for (int radius = 2; !best.valid && radius <= 8 && affordable(); radius *= 2)
    for (int p : {best_prefix - radius, best_prefix + radius})
      if (p >= 0 && p <= last && affordable()) {
        Candidate c = tryPrefix(p);
        if (betterCandidate(c, best, target)) best = std::move(c);
      }
  return best;
}

namespace {
// Rounds of coarser repairs where the fewest vertices found exceed the
// budget, and the least and most factor of each (the factor is the one that
// the repairs' share of the count asks for). Over the 126 rows only the truck
// at 1000 needs them: 1550 -> 1017 vertices anisotropically in one round of
// 2.25 (7.7 s with two rounds of 1.5 and every prefix tried again, 2.7 s now)
// and with --quads-only 1636 -> 1002 in two.
constexpr int kRepairCoarsenings = 3;
constexpr double kRepairCoarsening = 1.5, kMaxRepairCoarsening = 2.25;
}  // namespace

Pipeline::Candidate Pipeline::bestExtraction(int target) {
  repair_edge_ = std::sqrt(normalizedArea() / target);
  Candidate best = chooseExtraction(target);
  // The repairs' patches and the parts left as their own triangles are
  // coarsened to the output's edge whatever the prefix. Where they still
  // hold more than the budget once the search has done what it can (the
  // truck at 1000: 60 parts, 150 small holes, 1171 vertices with every
  // removable line gone), they coarsen further, as the uniform mode's
  // spacing search coarsens them with its spacing. Only while that can
  // close the gap: the repairs hold at least half the excess, and each round
  // takes a third of what is left (an engine of 90 parts at 1000 has 6345
  // vertices, 4418 of them in its lines, and gave 3 % a round: 3.7 s became
  // 8.9).
  const int last = static_cast<int>(sequence_.order.size());
  for (int round = 0;
       round < kRepairCoarsenings && best.valid && best.vertices > (1 + kTargetTolerance) * target;
       ++round) {
    const int excess = best.vertices - target;
    const int lines = sequence_.vertex_count.empty()
                          ? 0
                          : sequence_.vertex_count[std::clamp(best.removed, 0, last)];
    if (2 * (best.vertices - lines) < excess) break;
    // The repairs' vertices go as the inverse square of their edge.
    const double repairs = best.vertices - lines;
    const double factor = std::clamp(std::sqrt(repairs / std::max(repairs - excess, 1.0)),
                                     kRepairCoarsening, kMaxRepairCoarsening);
    const double previous = repair_edge_;
    repair_edge_ *= factor;
    Candidate coarser = chooseExtraction(target, best.removed);
    if (!betterCandidate(coarser, best, target)) {
      repair_edge_ = previous;
      break;
    }
    best = std::move(coarser);
    if (3 * (excess - (best.vertices - target)) < excess) break;
  }
  return best;
}

void Pipeline::forgetEliminations() {
  sequence_ = EliminationSequence();
  eliminations_.clear();
  installed_elimination_ = 0;
}

void Pipeline::installElimination(int index) {
  if (index == installed_elimination_ || index >= static_cast<int>(eliminations_.size())) return;
  eliminations_[installed_elimination_] = {takeGraph(), std::move(sequence_)};
  restoreGraph(std::move(eliminations_[index].graph));
  sequence_ = std::move(eliminations_[index].sequence);
  eliminations_[index] = Elimination();
  installed_elimination_ = index;
}

void Pipeline::extractForTarget(int target) {
  const auto start = Clock::now();
  progress("extraction", 0.0);
  extraction_candidates_ = 0;
  replacements_.by_edge.clear();  // made for this target's edges
  extraction_work_ = 0;
  // The pure quads' eliminations in their order, the first of equals kept:
  // a retarget chooses as a fresh run does.
  installElimination(0);
  Candidate best = bestExtraction(target);
  double best_edge = repair_edge_;
  int best_index = 0;
  const long long affordable = affordableRepairWork();
  for (int index = 1;
       index < static_cast<int>(eliminations_.size()) && extraction_work_ < affordable; ++index) {
    installElimination(index);
    Candidate other = bestExtraction(target);
    if (betterPureQuads(&other, &best, target)) {
      best = std::move(other);
      best_index = index;
      best_edge = repair_edge_;
    }
  }
  installElimination(best_index);
  repair_edge_ = best_edge;
  setResult(std::move(best), target);
  stats_.timings_ms["extraction"] = elapsedMs(start);
  progress("extraction", 1.0);
}

void Pipeline::setResult(Candidate&& best, int target) {
  // Last resort (no line set closes into the input's topology, e.g. a genus-100
  // plate or 1000 tiny spheres): the input triangles, never an invalid mesh.
  if (!best.valid) {
    best.extraction.mesh = toPolygonMesh(normalized_);
    best.extraction.repaired.assign(best.extraction.mesh.numFaces(), 1);
  }
  kept_lines_ = best.keep.empty() ? std::vector<char>(graph_.lines.size(), 1) : best.keep;
  stats_.eliminated_lines = best.removed;
  result_ = std::move(best.extraction.mesh);
  repaired_faces_ = std::move(best.extraction.repaired);
  repaired_faces_.resize(result_.numFaces(), 0);
  splitResultIntoQuads(&best);
  for (Vec3& p : result_.positions) p = denormalize(p);
  fillOutputStatistics();
  stats_.output.repaired_cells = best.valid ? best.repaired_cells : 0;
  double repaired_area = 0, total_area = 0;
  {
    const PolygonMesh mesh = normalizedResult();
    for (int f = 0; f < mesh.numFaces(); ++f) {
      const double a = faceArea(mesh.positions, mesh.face(f), mesh.faceSize(f));
      total_area += a;
      if (repaired_faces_[f]) repaired_area += a;
    }
  }
  stats_.output.repaired_area_fraction = total_area > 0 ? repaired_area / total_area : 0.0;
  stats_.output.target_vertices = target;
  const int v = result_.numVertices();
  stats_.output.target_reached = target <= 0 || std::abs(v - target) <= kTargetTolerance * target;
  // The notes say what the user did not get, each for its own reason.
  std::vector<std::string> notes;
  if (!best.valid) {
    notes.push_back("no line set gave a mesh with the input's topology; input triangles returned" +
                    std::string(options_.quads_only ? " (not made into quads)" : ""));
  } else if (best.replaced > 0) {
    notes.push_back(std::to_string(best.replaced) +
                    " part(s) that no line set closes remeshed from their own triangles "
                    "(coarsened to the spacing; quads where larger than a few cells)" +
                    (options_.quads_only ? " (made into pure quads)" : ""));
  }
  if (best.valid && !stats_.output.target_reached) notes.push_back(targetNote(v, target, best));
  stats_.output.note.clear();
  for (const std::string& n : notes)
    stats_.output.note += (stats_.output.note.empty() ? "" : "; ") + n;
}

std::string Pipeline::targetNote(int vertices, int target, const Candidate& best) const {
  const std::string got = std::to_string(vertices);
  if (vertices < target) {
    const int dense = sequence_.vertex_count.empty() ? 0 : sequence_.vertex_count.front();
    if (!sequence_.vertex_count.empty() && best.removed == 0)
      return "target not reachable: the dense lines give only " + got + " vertices";
    return "target vertex count not reached within 5% (got " + got +
           (dense > 0 ? ", dense " + std::to_string(dense) : "") + ")";
  }
  // Over the target: every part, hole and handle needs vertices of its own
  // (a boundary loop at least three), whatever the budget.
  const Statistics::Input& in = stats_.input;
  const int genus =
      std::max(0, (2 * in.components - in.euler_characteristic - in.boundary_loops) / 2);
  return "target " + std::to_string(target) + " not reached: " + got +
         " vertices are the fewest found for an input of " + std::to_string(in.components) +
         " part(s), " + std::to_string(in.boundary_loops) + " boundary loop(s) and genus " +
         std::to_string(genus);
}

bool Pipeline::retarget(int target_vertices, bool with_metrics) {
  if (!loaded() || graph_.nodes.empty()) throw InvalidInputError("retarget needs a remeshed model");
  // Uniform results, and targets whose dense lines are another bucket's (the
  // elimination of far denser lines than a target needs stops above it),
  // are a fresh run: a retarget always gives a fresh run's mesh.
  if (options_.mode == RemeshMode::Uniform ||
      denseBucket(std::max(target_vertices, 4)) !=
          denseBucket(std::max(options_.target_vertices, 4))) {
    RemeshOptions options = options_;
    options.target_vertices = target_vertices;
    remesh(options, with_metrics);
    return true;
  }
  const auto start = Clock::now();
  extractForTarget(std::max(target_vertices, 4));
  if (with_metrics)
    measure();
  else
    measureMeshOnly();
  stats_.timings_ms["retarget"] = elapsedMs(start);
  stats_.peak_memory_mb = peakMemoryMb();
  return false;
}

int Pipeline::budgetCount(const PolygonMesh& mesh) const {
  return options_.quads_only ? pureQuadVertexCount(mesh) : mesh.numVertices();
}

void Pipeline::splitResultIntoQuads(Candidate* best) {
  // The input triangles of a failed run stay as they are (the note says so).
  stats_.output.quads_only = options_.quads_only && best->valid;
  if (!stats_.output.quads_only) return;
  if (best->pure_quad_error >= 0) {  // made by the choice from this very mesh
    result_ = std::move(best->pure_quads);
    repaired_faces_ = std::move(best->pure_quad_flags);
    return;
  }
  result_ = pureQuadsOnInput(result_, &repaired_faces_);
}

PolygonMesh Pipeline::normalizedResult() const {
  PolygonMesh output = result_;
  for (Vec3& p : output.positions) p = (p - center_) / scale_;
  return output;
}

void Pipeline::measureMeshOnly() {
  quality_ = QualityReport();  // distance and alignment stay zero
  quality_.mesh = measureMeshQuality(normalizedResult());
  fillStatistics(quality_, stats_);
  stats_.timings_ms.erase("metrics");
  stats_.metrics_pending = true;
}

// "Creases kept": a crease point within 0.2 % of the diagonal of an output edge.
constexpr double kCreaseTolerance = 0.002;

void Pipeline::measure() {
  if (!loaded() || result_.numFaces() == 0)
    throw InvalidInputError("measure needs a remeshed model");
  const auto start = Clock::now();
  stats_.metrics_pending = false;
  progress("metrics", 0.0);
  // Metrics run in normalized units: the output is mapped back for them.
  quality_ = measureQuality(normalized_, inputTree(), normalizedResult(), curvature_.d1,
                            curvature_.k1, curvature_.k2, options_.quality);
  fillStatistics(quality_, stats_);
  stats_.quality.creases_kept = -1;
  if (!creases_.empty()) {
    stats_.quality.creases_kept =
        curveCoverage(curvePolylines(creases_, normalized_), normalizedResult(), kCreaseTolerance,
                      kCreaseTolerance / 2)
            .fraction();
  }
  stats_.timings_ms["metrics"] = elapsedMs(start);
  progress("metrics", 1.0);
}

const AabbTree& Pipeline::inputTree() {
  return takeOrBuild(input_tree_, input_tree_task_, [this] { return AabbTree(normalized_); });
}

void Pipeline::startInputTree() {
  // The metrics' tree over the input does not depend on the remesh. Started
  // once the parameterization's systems are freed, so it adds no peak memory.
  startAhead(input_tree_, input_tree_task_, [this] { return AabbTree(normalized_); });
}

const StarIndex& Pipeline::starIndex() {
  return takeOrBuild(star_index_, star_index_task_,
                     [this] { return StarIndex(*working_topology_); });
}

DenseLinesOptions Pipeline::denseOptions(double output_factor) {
  DenseLinesOptions options;
  options.crease_radius_factor = output_factor;
  // Two corners closer than half an output edge make a side the short-side
  // collapse would take anyway; over the dense spacing the truck's 150 small
  // holes kept 838 border vertices at 1000 anisotropically (1203 in all),
  // now 798 (1171); over the 63 anisotropic rows RMS 0.998x, Hausdorff
  // 0.995x (the uniform mode's factor is 1).
  options.lines.corner_window *= output_factor;
  options.pgp.star_index = &starIndex();
  if (!creases_.empty()) options.crease_edges = &working_crease_edges_;
  return options;
}

void Pipeline::startStarIndex() {
  // Connectivity only, and the field's solves leave the second core idle.
  startAhead(star_index_, star_index_task_, [this] { return StarIndex(*working_topology_); });
}

namespace {

bool sameFieldOptions(const CrossFieldOptions& a, const CrossFieldOptions& b) {
  return a.scale == b.scale && a.normal_smoothing == b.normal_smoothing &&
         a.max_normal_deviation == b.max_normal_deviation &&
         a.alignment_weight == b.alignment_weight && a.min_coherence == b.min_coherence &&
         a.full_coherence == b.full_coherence && a.significant_turn == b.significant_turn &&
         a.eigen_iterations == b.eigen_iterations && a.eigen_refinements == b.eigen_refinements &&
         a.direct_solver_max_vertices == b.direct_solver_max_vertices &&
         a.dipole_distance == b.dipole_distance;
}

bool sameCreaseOptions(const CreaseOptions& a, const CreaseOptions& b) {
  if (a.angle <= 0 && b.angle <= 0) return true;  // off either way
  return a.angle == b.angle && a.min_curve_length == b.min_curve_length &&
         a.min_contrast == b.min_contrast && a.corner_angle == b.corner_angle && a.scale == b.scale;
}

// The frequency multiplier m (1…4) of the working mesh for a spacing: the
// smallest whose refinement (edges at most m·s/2) stays within max_faces.
// Longest-edge bisection leaves about 5.9 triangles per (edge bound)² of
// area (measured on the real models); faces already small count once.
int workingMultiplier(const TriangleMesh& mesh, double spacing, int max_faces) {
  std::vector<double> areas(mesh.numFaces());
  for (int f = 0; f < mesh.numFaces(); ++f) areas[f] = triangleArea(mesh, f);
  constexpr double kFacesPerSquare = 5.9;
  for (int m = 1; m < 4; ++m) {
    const double h = m * spacing / 2;
    double faces = 0;
    for (double a : areas) faces += std::max(1.0, kFacesPerSquare * a / (h * h));
    if (faces <= std::max<double>(max_faces, mesh.numFaces())) return m;
  }
  return 4;
}

}  // namespace

void Pipeline::computeField(const RemeshOptions& options, double spacing, double field_scale,
                            double output_spacing, double output_factor) {
  if (!topology_) topology_.emplace(normalized_);
  // Creases are judged at half the output's spacing: a groove, seam or
  // chamfer narrower than that bends there and back within one output cell.
  // Over the two faces only, a scan's seams and grooves were creases (the
  // boot: 190 curves, 1.7-1.9x the RMS without creases at 1000-2000) and so
  // were a smooth casting's few sharp triangles (the rocker arm: 9, 1.6-2.2x).
  CreaseOptions crease_options = options.creases;
  if (crease_options.scale == 0) crease_options.scale = 0.5 * output_spacing;
  const bool same =
      working_topology_ && working_spacing_ == spacing && working_field_scale_ == field_scale &&
      working_options_.working_max_faces == options.working_max_faces &&
      working_options_.curvature.smoothing_iterations == options.curvature.smoothing_iterations &&
      sameFieldOptions(working_options_.field, options.field) &&
      sameCreaseOptions(working_options_.creases, crease_options);
  if (!creases_detected_ || !sameCreaseOptions(creases_options_, crease_options)) {
    creases_ = detectCreases(normalized_, *topology_, crease_options,
                             stats_.input.marked_edges > 0 ? &marked_edges_ : nullptr);
    creases_options_ = crease_options;
    creases_detected_ = true;
    stats_.input.creases = static_cast<int>(creases_.curves.size());
    stats_.input.crease_length = creases_.length;  // normalized: relative to the diagonal
    stats_.input.crease_corners = static_cast<int>(creases_.corners.size());
  }
  if (same) {
    builder_ =
        std::make_unique<DenseLineBuilder>(working_.mesh, *working_topology_, field_,
                                           denseOptions(output_factor), &working_.face_origin);
    return;
  }
  auto start = Clock::now();
  progress("working_mesh", 0.0);
  if (star_index_task_.valid()) star_index_task_.wait();  // it reads working_topology_
  star_index_task_ = std::future<StarIndex>();
  star_index_.reset();
  builder_.reset();
  WorkingMeshOptions wo;
  const int m = workingMultiplier(normalized_, spacing, options.working_max_faces);
  wo.max_edge = m * spacing / 2;
  wo.max_faces = std::max(2 * options.working_max_faces, 2 * normalized_.numFaces());
  working_ = refineLongEdges(normalized_, *topology_, wo);
  working_topology_.emplace(working_.mesh);
  startStarIndex();
  stats_.working_mesh_faces = working_.mesh.numFaces();
  stats_.timings_ms["working_mesh"] = elapsedMs(start);
  progress("working_mesh", 1.0);
  start = Clock::now();
  progress("curvature", 0.0);
  curvature_ = computeCurvature(normalized_, *topology_, options.curvature);
  const PrincipalCurvature working_curvature =
      computeCurvature(working_.mesh, *working_topology_, options.curvature);
  stats_.timings_ms["curvature"] = elapsedMs(start);
  progress("curvature", 1.0);
  start = Clock::now();
  progress("cross_field", 0.0);
  CrossFieldOptions fo = options.field;
  fo.scale = field_scale;
  std::vector<Vec3> crease_tangents;
  working_crease_edges_.clear();
  if (!creases_.empty()) {
    working_crease_edges_ = creaseEdgesOf(*working_topology_, working_.input_edge, creases_);
    crease_tangents =
        creaseTangents(working_.mesh, *working_topology_,
                       creaseNetwork(working_.mesh, *working_topology_, working_crease_edges_,
                                     options.creases.corner_angle));
    fo.fixed_directions = &crease_tangents;
  }
  field_ = computeCrossField(working_.mesh, *working_topology_, working_curvature, fo);
  stats_.singularities = static_cast<int>(field_.singularities.size());
  stats_.singularity_indices.clear();
  for (const FieldSingularity& s : field_.singularities)
    stats_.singularity_indices.push_back(s.index());
  stats_.timings_ms["cross_field"] = elapsedMs(start);
  progress("cross_field", 1.0);
  working_spacing_ = spacing;
  working_field_scale_ = field_scale;
  working_options_ = options;
  working_options_.creases = crease_options;
  builder_ = std::make_unique<DenseLineBuilder>(working_.mesh, *working_topology_, field_,
                                                denseOptions(output_factor), &working_.face_origin);
}

const Topology& Pipeline::topology() const {
  if (!topology_) throw InvalidInputError("no topology: call remesh() first");
  return *topology_;
}

std::vector<std::pair<Vec3, double>> Pipeline::singularityPositions() const {
  std::vector<std::pair<Vec3, double>> out;
  const TriangleMesh& m = working_.mesh;
  for (const FieldSingularity& s : field_.singularities) {
    if (s.face < 0 || s.face >= m.numFaces()) continue;
    const auto& t = m.triangles[s.face];
    out.emplace_back(denormalize((m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3.0),
                     s.index());
  }
  return out;
}

std::vector<PolylineGroup> Pipeline::fieldPolylines() const {
  const TriangleMesh& m = working_.mesh;
  if (field_.directions.empty() || !working_topology_) return {};
  // Segments centred at each vertex (at most ~40k of them), 0.4 × the mean edge length long.
  const Topology& topo = *working_topology_;
  double length = 0.0;
  for (int e = 0; e < topo.numEdges(); ++e) {
    const int h = topo.edgeHalfedge(e);
    length += (m.positions[topo.from(h)] - m.positions[topo.to(h)]).norm();
  }
  length = topo.numEdges() > 0 ? 0.4 * length / topo.numEdges() : 0.0;
  const int stride = std::max(1, m.numVertices() / 40000);
  PolylineGroup d1{"field_d1", {}}, d2{"field_d2", {}};
  for (int v = 0; v < m.numVertices(); v += stride) {
    if (topo.vertexHalfedge(v) < 0) continue;  // isolated: no field
    const Vec3& p = m.positions[v];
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
    if (n == 4)
      ++out.quads;
    else if (n == 3)
      ++out.triangles;
    else
      ++out.other_polygons;
  }
  const PolygonMeshCheck check = checkPolygonMesh(result_);
  out.boundary_edges = check.boundary_edges;
  out.nonmanifold_edges = check.nonmanifold_edges;
  out.components = check.components;
  out.boundary_loops = check.boundary_loops;
  out.euler_characteristic = check.euler_characteristic;
}

}  // namespace aq
