#include "pipeline.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "errors.h"
#include "quad_split.h"
#include "topology.h"

namespace aq {

using Clock = std::chrono::steady_clock;

Pipeline::Pipeline(ProgressCallback progress) : progress_(std::move(progress)) {}

namespace {

struct Answer {
  bool valid;
  int replaced;  // components left as input triangles
  int vertices;
};

// Whether a is a better result than b for the vertex target.
bool betterAnswer(const Answer& a, const Answer& b, int target) {
  if (a.valid != b.valid) return a.valid;
  auto within = [target](const Answer& c, double tolerance) {
    return std::abs(c.vertices - target) <= tolerance * target;
  };
  // A whole quad mesh within 10 % beats a closer one with components left
  // as triangles (they are the worst of the output).
  const bool whole_a = a.replaced == 0 && within(a, 0.1),
             whole_b = b.replaced == 0 && within(b, 0.1);
  if (whole_a != whole_b) return whole_a;
  // A tiny or huge mesh with the right topology is no answer: closeness first.
  const bool far_a = !within(a, 0.3), far_b = !within(b, 0.3);
  if (far_a != far_b) return !far_a;
  if (a.replaced != b.replaced) return a.replaced < b.replaced;
  return std::abs(a.vertices - target) < std::abs(b.vertices - target);
}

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
  // Fitted above VmHWM of whole runs (Release, x86-64, after the in-place
  // block assembly): tori of 100k and 1M triangles peaked at 125 and 1181 MB
  // (1.2 KB per input triangle), the bunny (69k) at 93 MB. The compact PGP
  // blocks brought them to 128, 876 and 93 MB (in-process): the fit is now
  // conservative at large inputs, kept so as not to loosen the refusal. Smaller inputs are
  // refined for the dense lines, a floor of a 16k-triangle mesh's worth; large
  // targets refine further (a 5120-triangle sphere: 140 MB at 20000 target
  // vertices, 373 MB at 100000: ~3.6-5 KB per target vertex). ~30 % margin.
  constexpr double kBase = 16.0, kPerTriangle = 1.6e-3, kMinTriangles = 16000,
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
  checkMemoryLimit(soup.triangles.size(), 0, limits, name_);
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
  checkMemoryLimit(soup.triangles.size(), 0, limits, name_);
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
  if (star_index_task_.valid()) star_index_task_.wait();  // it reads topology_
  star_index_task_ = std::future<StarIndex>();
  star_index_.reset();
  topology_.reset();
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
  normalized_ = mesh_;
  for (Vec3& p : normalized_.positions) p = (p - center_) / scale_;
  result_ = PolygonMesh();
  topology_.emplace(std::move(topology));  // normalizing moves no vertex between faces
  curvature_ = PrincipalCurvature();
  field_ = CrossField();
  input_tree_.reset();
  graph_ = LineGraph();
  kept_lines_.clear();
  hidden_lines_.clear();
  fine_lines_.clear();
  sequence_ = EliminationSequence();
  quality_ = QualityReport();
  stats_.timings_ms["clean"] = elapsedMs(start);
  progress("clean", 1.0);
}

void Pipeline::remesh(const RemeshOptions& options) {
  if (!loaded()) throw InvalidInputError("no mesh loaded");
  checkMemoryLimit(normalized_.triangles.size(), options.target_vertices, options.limits, name_);
  const auto start = Clock::now();
  stats_.mode = options.mode == RemeshMode::Uniform ? "uniform" : "anisotropic";
  stats_.output.target_vertices = options.target_vertices;
  options_ = options;
  computeField(options);
  if (options.mode == RemeshMode::Uniform) {
    sequence_ = EliminationSequence();
    checked_sequence_.reset();
    stats_.timings_ms["elimination"] = 0.0;
    remeshUniform(options);
  } else {
    remeshAnisotropic(options);
  }
  measure();
  double total = elapsedMs(start);
  for (const char* s : {"load", "clean"}) total += stats_.timings_ms[s];
  stats_.timings_ms["total"] = total;
  stats_.peak_memory_mb = peakMemoryMb();
}

std::vector<PolylineGroup> Pipeline::linePolylines() const {
  std::vector<PolylineGroup> groups{
      {"family0_kept", {}}, {"family1_kept", {}}, {"family0_removed", {}}, {"family1_removed", {}}};
  const size_t n = graph_.lines.size();
  for (size_t l = 0; l < n + fine_lines_.size(); ++l) {
    if (l < hidden_lines_.size() && hidden_lines_[l]) continue;
    const DenseLine& line = l < n ? graph_.lines[l] : fine_lines_[l - n];
    if (line.family < 0 || line.points.size() < 2) continue;  // boundary loops: the mesh border
    const bool kept = l >= n || l >= kept_lines_.size() || kept_lines_[l];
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

void Pipeline::remeshUniform(const RemeshOptions& options) {
  const int target = std::max(options.target_vertices, 4);
  const double area = normalizedArea();
  // A quad mesh of spacing s has about area / s² vertices.
  double spacing =
      options.spacing > 0 ? options.spacing : std::sqrt(area / quadDominantTarget(target));
  DenseLineBuilder builder(normalized_, *topology_, field_, denseOptions());
  double ms_param = 0, ms_trace = 0, ms_extract = 0;
  struct Candidate {
    double spacing = 0;
    int vertices = 0;
    bool valid = false;
    int replaced = 0;                   // components left as input triangles
    int levels = 0;                     // refinement levels of the mesh the graph lies on
    double fine_factor = 0;             // > 0: failed components meshed at this × spacing
    std::vector<char> hidden_lines;     // per line of graph: on a part meshed finer
    std::vector<DenseLine> fine_lines;  // the finer lines of those parts
    LineGraph graph;
    PolygonMesh mesh;
  };
  Candidate best;
  bool have_best = false;
  auto within = [&](const Candidate& c, double tolerance) {
    return std::abs(c.vertices - target) <= tolerance * target;
  };
  auto better = [&](const Candidate& a, const Candidate& b) {  // a better than b?
    return betterAnswer({a.valid, a.replaced, a.vertices}, {b.valid, b.replaced, b.vertices},
                        target);
  };
  // Where a spacing gives the right count but a component does not close
  // (coarse boundary-heavy parts: suzanne's head at 2000 vertices fails for
  // 6 of 8 spacings between 0.017 and 0.021 and works at 0.018 and 0.022),
  // nearby spacings are tried: the cells change with the phase alignment.
  const double kJitter[] = {0.965, 1.035, 0.93, 1.07, 0.9, 1.1};
  int jitter = 0;
  double jitter_base = 0;
  const double spacing0 = spacing;
  const int max_tries = options.spacing > 0 ? 1 : 8;
  for (int it = 0; it < max_tries; ++it) {
    progress("parameterization", static_cast<double>(it) / max_tries);
    DenseLines dense = builder.build(spacing);
    ms_param += dense.parameterization_ms;
    ms_trace += dense.tracing_ms;
    progress("tracing", static_cast<double>(it + 1) / max_tries);
    const auto t = Clock::now();
    Extraction ex = extractMesh(dense.graph);
    // Before any fallback: drives the secant.
    const int v = budgetCount(ex.mesh);
    int replaced =
        replaceFailedComponents(normalized_, *topology_, dense.graph, dense.refinement_levels, &ex);
    if (replaced > 0) {
      // Some component's cells do not close with pruned singular ends: retry
      // with the lines joined at singularity nodes (tracing is cheap).
      LineOptions alt;
      alt.connect_singularities = !alt.connect_singularities;
      LineGraph g2 = traceLines(*dense.mesh, *dense.topology, dense.param, alt);
      Extraction ex2 = extractMesh(g2);
      const int replaced2 =
          replaceFailedComponents(normalized_, *topology_, g2, dense.refinement_levels, &ex2);
      if (replaced2 < replaced) {
        ex = std::move(ex2);
        dense.graph = std::move(g2);
        replaced = replaced2;
      }
    }
    ms_extract += elapsedMs(t);
    Candidate c;
    c.spacing = spacing;
    const PolygonMeshCheck check = checkPolygonMesh(ex.mesh);
    c.vertices = budgetCount(ex.mesh, check);
    // A large part did not close when its input triangles put the count over twice the target.
    const bool large_part_open = replaced > 0 && c.vertices > 2 * target;
    c.valid = sameTopologyAsInput(check);
    c.replaced = replaced;
    c.levels = dense.refinement_levels;
    c.graph = std::move(dense.graph);
    c.mesh = std::move(ex.mesh);
    if (!have_best || better(c, best)) {
      best = std::move(c);
      have_best = true;
    }
    progress("extraction", static_cast<double>(it + 1) / max_tries);
    if (best.valid && best.replaced == 0 && within(best, 0.04)) break;
    if (best.valid && best.replaced > 0 && within(best, 0.1) && jitter < 6) {
      spacing = best.spacing * kJitter[jitter++];
      continue;
    }
    // The same where this spacing's count is near the target but a large
    // part did not close (a hole no line reached: the whole bunny at 600
    // vertices), while the best so far is a whole mesh too far from the
    // target. Small failed parts are left to the finer spacing below.
    if (large_part_open && std::abs(v - target) <= 0.1 * target && !within(best, 0.1) &&
        jitter < 6) {
      if (jitter == 0) jitter_base = spacing;
      spacing = jitter_base * kJitter[jitter++];
      continue;
    }
    // Vertices ∝ spacing⁻²: secant step in log space, damped.
    const double ratio = v > 0 ? std::sqrt(static_cast<double>(v) / target) : 0.5;
    spacing *= std::clamp(ratio, 0.5, 2.0) * (v > 0 && ratio > 0.999 && ratio < 1.001 ? 0.99 : 1.0);
    spacing = std::clamp(spacing, 0.25 * spacing0, 4.0 * spacing0);
  }
  // A part that does not close at the target spacing (a thin tube: the
  // teapot's spout at 500 vertices) can take its cells from a finer spacing
  // while the others keep the target's: parts share no edge, and the count
  // grows only by the small part's share.
  if (best.valid && best.replaced > 0 && options.spacing <= 0) {
    const Extraction coarse = extractMesh(best.graph);  // before any replacement
    // The input component a line runs on (lines stay on their part).
    const std::vector<int>& component = topology_->faceComponent();
    auto lineComponent = [&](const DenseLine& line, int levels) {
      for (const LinePoint& p : line.points)
        if (p.face >= 0) return component[p.face >> (2 * levels)];
      return -1;
    };
    for (double factor : {0.8, 0.65, 0.5, 0.4}) {
      DenseLines fine = builder.build(best.spacing * factor);
      ms_param += fine.parameterization_ms;
      ms_trace += fine.tracing_ms;
      const auto t = Clock::now();
      const Extraction fine_ex = extractMesh(fine.graph);
      Extraction composed;
      std::vector<int> source_of;
      const int left = composeComponents(
          normalized_, *topology_,
          {{&best.graph, &coarse, best.levels}, {&fine.graph, &fine_ex, fine.refinement_levels}},
          &composed, &source_of);
      ms_extract += elapsedMs(t);
      if (left >= best.replaced) continue;
      Candidate c;
      c.spacing = best.spacing;
      const PolygonMeshCheck check = checkPolygonMesh(composed.mesh);
      c.vertices = budgetCount(composed.mesh, check);
      c.valid = sameTopologyAsInput(check);
      c.replaced = left;
      c.levels = best.levels;
      c.fine_factor = factor;
      c.mesh = std::move(composed.mesh);
      if (!better(c, best)) continue;
      c.graph = best.graph;
      c.hidden_lines.assign(c.graph.lines.size(), 0);
      for (size_t l = 0; l < c.graph.lines.size(); ++l) {
        const int part = lineComponent(c.graph.lines[l], c.levels);
        c.hidden_lines[l] = part >= 0 && source_of[part] != 0;
      }
      for (DenseLine& line : fine.graph.lines) {
        const int part = lineComponent(line, fine.refinement_levels);
        if (part < 0 || source_of[part] != 1) continue;
        for (LinePoint& p : line.points) p.node = p.face = p.edge = -1;  // of another graph
        c.fine_lines.push_back(std::move(line));
      }
      best = std::move(c);
      if (best.replaced == 0) break;
    }
  }
  startInputTree();  // the fallback's checks and the metrics need it
  // Fallback where no spacing gave a whole quad mesh near the target (small
  // holes and thin parts at coarse spacings: suzanne at 1000 and 2000
  // vertices, the teapot at 500): dense lines at half the spacing, then the
  // densest lines removed first, with the elimination's validity back-off.
  const bool whole = best.valid && best.replaced == 0 && within(best, 0.1);
  // A closed part needs about 8 vertices for quads (a cube): below that the
  // budget cannot be met by any line set, and the fallback would only spend time.
  const bool feasible = quadDominantTarget(target) >= 8 * stats_.input.components;
  if (!whole && feasible && options.spacing <= 0) {
    remeshAnisotropic(options, true);
    const int v = result_.numVertices();
    // Quads beat components left as triangles; otherwise the closer count wins.
    const bool closer =
        std::abs(v - target) <= std::max(0.1 * target, 1.0 * std::abs(best.vertices - target));
    if (extraction_valid_ && (closer || !best.valid || best.replaced > 0)) {
      stats_.timings_ms["parameterization"] += ms_param;
      stats_.timings_ms["tracing"] += ms_trace;
      stats_.timings_ms["extraction"] += ms_extract;
      const std::string why = !best.valid ? "no line set closed"
                              : best.replaced > 0
                                  ? std::to_string(best.replaced) + " component(s) did not close"
                                  : "no spacing came within 10%";
      stats_.output.note = (stats_.output.note.empty() ? "" : stats_.output.note + "; ") +
                           "uniform lines by removing the densest of a twice as dense set (at the "
                           "target spacing " +
                           why + ")";
      return;
    }
    ms_param += stats_.timings_ms["parameterization"];
    ms_trace += stats_.timings_ms["tracing"];
    ms_extract += stats_.timings_ms["extraction"];
  }
  stats_.timings_ms.erase("elimination");
  progress("parameterization", 1.0);
  progress("tracing", 1.0);
  progress("extraction", 1.0);
  stats_.timings_ms["parameterization"] = ms_param;
  stats_.timings_ms["tracing"] = ms_trace;
  stats_.timings_ms["extraction"] = ms_extract;
  graph_ = std::move(best.graph);
  kept_lines_.assign(graph_.lines.size(), 1);
  hidden_lines_ = std::move(best.hidden_lines);
  fine_lines_ = std::move(best.fine_lines);
  stats_.dense.lines = graph_.numInteriorLines();
  stats_.dense.nodes = static_cast<int>(graph_.nodes.size());
  stats_.dense.spacing = best.spacing;
  stats_.eliminated_lines = 0;
  if (!best.valid) best.mesh = toPolygonMesh(normalized_);  // never an invalid mesh
  result_ = std::move(best.mesh);
  splitResultIntoQuads(best.valid);
  for (Vec3& p : result_.positions) p = denormalize(p);
  fillOutputStatistics();
  const int v = result_.numVertices();
  stats_.output.target_reached = options.spacing > 0 || std::abs(v - target) <= 0.05 * target;
  stats_.output.note.clear();
  if (!best.valid)
    stats_.output.note =
        "no spacing gave a mesh with the input's topology; input triangles returned" +
        std::string(options.quads_only ? " (not split into quads)" : "");
  else if (best.replaced > 0)
    stats_.output.note =
        std::to_string(best.replaced) +
        " component(s) too small or too holed for the spacing kept as input triangles" +
        (options.quads_only ? " (split into quads)" : "");
  if (best.valid && best.fine_factor > 0) {
    char factor[16];
    std::snprintf(factor, sizeof factor, "%.2f", best.fine_factor);
    stats_.output.note = (stats_.output.note.empty() ? "" : stats_.output.note + "; ") +
                         "part(s) too thin for the target spacing meshed at " + factor +
                         "× the spacing";
  } else if (!stats_.output.target_reached)
    stats_.output.note =
        "target vertex count not reached within 5% (got " + std::to_string(v) + ")";
}

int denseBucket(int target_vertices) {
  int bucket = 2048;
  while (bucket < target_vertices && bucket < (1 << 28)) bucket *= 2;
  return bucket;
}

double Pipeline::normalizedArea() const {
  double area = 0;
  for (const auto& t : normalized_.triangles)
    area += 0.5 * (normalized_.positions[t[1]] - normalized_.positions[t[0]])
                      .cross(normalized_.positions[t[2]] - normalized_.positions[t[0]])
                      .norm();
  return area;
}

// The uniform fallback's widest gap, in target spacings (a quad grid of the
// target spacing has gaps of 1).
// 1.6 lets a removal merge a full and a half gap; 2.0 reached the targets
// but starved the teapot's body at 500 vertices (RMS 0.052 instead of 0.003).
constexpr double kMaxUniformGap = 1.6;
// The wider bound tried where the strict one leaves the count over the target.
constexpr double kRelaxedUniformGap = 2.2;
// Measured on the seven real models at 500…4000 vertices: 6 improved every row
// below 2048 vertices (RMS vs uniform: fandisk@500 1.29 -> 0.79, spot@500
// 1.48 -> 1.06, suzanne@1000 1.93 -> 1.37) and changed none above; 3–5 missed
// low targets (the bound is relative to the bucket, ≥ 2048 vertices).
constexpr double kMaxAnisotropicGap = 6.0;

std::function<bool(const std::vector<char>&)> Pipeline::checkedRemovals() const {
  const long max_checks = std::max<long>(500, 20'000'000L / std::max<long>(1, graph_.nodes.size()));
  return [this, checks = 0L, max_checks](const std::vector<char>& keep) mutable {
    if (++checks > max_checks) return false;
    return sameTopologyAsInput(checkPolygonMesh(extractMesh(graph_, keep).mesh));
  };
}

void Pipeline::runElimination(const EliminationOptions& options,
                              const std::function<void(double)>& report) {
  elimination_options_ = options;
  checked_sequence_.reset();  // it belongs to the previous sequence
  sequence_ = eliminateLines(graph_, options, report);
}

void Pipeline::remeshAnisotropic(const RemeshOptions& options, bool uniform_lines) {
  const int target = std::max(options.target_vertices, 4);
  // The elimination needs room to choose: dense lines with several times the
  // target's vertices (a quad grid of spacing s has about area / s² vertices).
  // The dense spacing depends on the target's power-of-two bucket only, so a
  // retarget within the bucket gives exactly the mesh of a fresh run.
  const double kDenseFactor = std::max(options.dense_factor, 1.0);
  const double area = normalizedArea();
  const int bucket = denseBucket(quadDominantTarget(target));
  double spacing =
      options.spacing > 0 ? options.spacing : std::sqrt(area / (kDenseFactor * bucket));
  DenseLineBuilder builder(normalized_, *topology_, field_, denseOptions());
  double ms_param = 0, ms_trace = 0;
  DenseLines dense;
  for (int attempt = 0; attempt < 3; ++attempt) {
    progress("parameterization", attempt / 3.0);
    dense = builder.build(spacing);
    ms_param += dense.parameterization_ms;
    ms_trace += dense.tracing_ms;
    // Too few nodes to reach the target by removing lines: go denser (automatic spacing only).
    int vertices = 0;
    for (const LineNode& n : dense.graph.nodes) vertices += n.kind != NodeKind::SingularEnd;
    if (options.spacing > 0 || vertices >= 1.5 * bucket) break;
    spacing *= std::clamp(std::sqrt(std::max(vertices, 1) / (kDenseFactor * bucket)), 0.3, 0.9);
  }
  // The elimination starts from the dense mesh: it must be valid. Where it is
  // not (a defect near a singularity at this phase alignment), a spacing a
  // percent or two away usually is.
  auto denseValid = [this](const LineGraph& graph) {
    return sameTopologyAsInput(checkPolygonMesh(extractMesh(graph).mesh));
  };
  if (!denseValid(dense.graph)) {
    for (double factor : {0.985, 1.015}) {  // each try is a full parameterization: few
      DenseLines retry = builder.build(spacing * factor);
      ms_param += retry.parameterization_ms;
      ms_trace += retry.tracing_ms;
      if (denseValid(retry.graph)) {
        dense = std::move(retry);
        spacing *= factor;
        break;
      }
    }
  }
  progress("parameterization", 1.0);
  progress("tracing", 1.0);
  stats_.timings_ms["parameterization"] = ms_param;
  stats_.timings_ms["tracing"] = ms_trace;
  graph_ = std::move(dense.graph);
  hidden_lines_.clear();
  fine_lines_.clear();
  refinement_levels_ = dense.refinement_levels;
  stats_.dense.lines = graph_.numInteriorLines();
  stats_.dense.nodes = static_cast<int>(graph_.nodes.size());
  stats_.dense.spacing = spacing;

  startInputTree();  // on a second thread during the elimination
  const auto start = Clock::now();
  EliminationOptions eo;
  eo.uniform = uniform_lines;
  // A removal may not open a gap wider than kMaxAnisotropicGap spacings of a
  // uniform mesh of the bucket's size (the sequence must not depend on the
  // target inside a bucket). Without it a low budget could starve a whole
  // part: teapot at 500 vertices lost most of its body (RMS 0.052, now 0.003).
  // Uniform removal does not keep the lines around small holes and thin parts
  // as E(L) does: every removal is checked by an extraction (sub-millisecond
  // to a few ms each), so every prefix is valid. Bounded work (deterministic):
  // about 2·10⁷ node visits, then no more removals.
  if (uniform_lines) {
    eo.max_gap = kMaxUniformGap * std::sqrt(area / quadDominantTarget(target));
    eo.accept = checkedRemovals();
  } else {
    eo.max_gap = kMaxAnisotropicGap * std::sqrt(area / bucket);
  }
  eo.alpha_n = options.alpha_n;
  eo.alpha_v = options.alpha_v;
  eo.max_aspect = options.max_aspect;
  progress("elimination", 0.0);
  runElimination(eo, [this](double f) { progress("elimination", f); });
  progress("elimination", 1.0);
  extractForTarget(target);
  const int strict_vertices = result_.numVertices();
  if (uniform_lines && extraction_valid_ && strict_vertices > 1.1 * target) {
    // Parts that must stay dense can push the count over the target under
    // the strict gap bound (suzanne at 1000: 1214 vertices). A wider bound is
    // kept only if the distance to the input does not grow by more than half:
    // on the teapot at 500 it starved the body (Hausdorff 0.033 -> 0.14).
    const double strict_hausdorff = resultHausdorff();
    const PolygonMesh strict_result = result_;
    const Statistics strict_stats = stats_;
    const EliminationSequence strict_sequence = sequence_;
    const std::vector<char> strict_kept = kept_lines_;
    eo.max_gap = kRelaxedUniformGap * std::sqrt(area / quadDominantTarget(target));
    eo.accept = checkedRemovals();
    // The stage already reported 1: only the cancellation check is wanted here.
    runElimination(eo, [this](double) { progress("elimination", 1.0); });
    extractForTarget(target);
    const int v = result_.numVertices();
    const bool keep_relaxed = extraction_valid_ &&
                              std::abs(v - target) < std::abs(strict_vertices - target) &&
                              resultHausdorff() <= 1.5 * strict_hausdorff;
    if (!keep_relaxed) {
      result_ = strict_result;
      stats_ = strict_stats;
      sequence_ = strict_sequence;
      kept_lines_ = strict_kept;
      extraction_valid_ = true;
    }
  }
  stats_.timings_ms["elimination"] = elapsedMs(start) - stats_.timings_ms["extraction"];
}

double Pipeline::resultHausdorff() {
  return measureDistance(normalized_, inputTree(), normalizedResult()).hausdorff;
}

Pipeline::ExtractionChoice Pipeline::chooseExtraction(const EliminationSequence& sequence,
                                                      int target) {
  const int nl = static_cast<int>(graph_.lines.size());
  const int last = static_cast<int>(sequence.order.size());
  using Candidate = ExtractionChoice;
  auto tryMask = [&](int prefix, std::vector<char> keep) {
    Candidate c;
    c.prefix = prefix;
    Extraction ex = extractMesh(graph_, keep);
    c.keep = std::move(keep);
    c.removed = static_cast<int>(std::count(c.keep.begin(), c.keep.end(), 0));
    const PolygonMeshCheck check = checkPolygonMesh(ex.mesh);
    c.vertices = budgetCount(ex.mesh, check);
    c.valid = sameTopologyAsInput(check);
    c.mesh = std::move(ex.mesh);
    return c;
  };
  auto tryPrefix = [&](int prefix) { return tryMask(prefix, sequence.keepMask(prefix, nl)); };
  auto better = [target](const Candidate& a, const Candidate& b) {
    if (a.valid != b.valid) return a.valid;
    const int da = std::abs(a.vertices - target), db = std::abs(b.vertices - target);
    return da != db ? da < db : a.removed < b.removed;
  };
  // 1. The longest prefix that stays at or above the target (the sequence's
  //    counts are close estimates of the extracted ones).
  int sequence_target = quadDominantTarget(target);  // what vertex_count estimates
  auto prefixFor = [&](int vertices) {
    int p = 0;
    while (p < last && sequence.vertex_count[p + 1] >= vertices) ++p;
    return p;
  };
  int prefix = prefixFor(sequence_target);
  Candidate best = tryPrefix(prefix);
  // --quads-only: V + E + F is about 4V, less where the mesh has larger
  // polygons (cheburashka at 2000: 3.7V). The ratio of the first
  // extraction corrects the estimate once.
  if (options_.quads_only && best.valid && best.vertices > 0) {
    sequence_target = static_cast<int>(
        std::lround(static_cast<double>(target) * best.mesh.numVertices() / best.vertices));
    const int corrected = prefixFor(sequence_target);
    if (corrected != prefix) {
      Candidate c = tryPrefix(corrected);
      if (better(c, best)) {
        best = std::move(c);
        prefix = corrected;
      }
    }
  }
  // 2. Whole lines are long (hundreds of nodes on a CAD part), so one
  //    removal can jump over the budget. From the prefixes just above and
  //    just below the target, remove later lines of the sequence or put back
  //    earlier ones (both in sequence order) whenever that brings the count
  //    closer. Extractions are sub-millisecond; the scan is bounded.
  auto refine = [&](Candidate c) {
    int budget = 160;
    // remove: drop later lines while above the target; else restore earlier ones while below.
    for (const bool remove : {true, false}) {
      for (int j = remove ? c.prefix : c.prefix - 1; j >= 0 && j < last && budget > 0 && c.valid;
           j += remove ? 1 : -1) {
        if ((remove ? c.vertices <= target : c.vertices >= target) ||
            std::abs(c.vertices - target) <= 0.01 * target)
          break;
        const int line = sequence.order[j];
        if ((c.keep[line] != 0) != remove) continue;
        std::vector<char> keep = c.keep;
        keep[line] = remove ? 0 : 1;
        Candidate t = tryMask(c.prefix, std::move(keep));
        --budget;
        if (t.valid && std::abs(t.vertices - target) < std::abs(c.vertices - target))
          c = std::move(t);
      }
    }
    return c;
  };
  if (best.valid && std::abs(best.vertices - target) > 0.01 * target) {
    Candidate above = refine(best);
    if (better(above, best)) best = std::move(above);
    if (prefix < last && std::abs(best.vertices - target) > 0.01 * target) {
      Candidate below = refine(tryPrefix(prefix + 1));
      if (better(below, best)) best = std::move(below);
    }
  }
  // 3. Invalid (a removal broke a cell): search neighbouring prefixes, wider if needed.
  const int centre = best.prefix;
  for (int radius = 4; !best.valid && radius <= 64; radius *= 4) {
    for (int p = std::max(0, centre - radius); p <= std::min(last, centre + radius); ++p) {
      Candidate c = tryPrefix(p);
      if (better(c, best)) best = std::move(c);
    }
  }
  if (!best.valid) {
    Candidate dense = tryPrefix(0);
    if (dense.valid) best = std::move(dense);
  }
  // 4. A part no line set closes (too small or too holed for the dense
  //    lines) makes every prefix near the target invalid: the nearest prefix
  //    with such components as input triangles, when no valid line set comes
  //    within 10 % of the target.
  if (!best.valid || std::abs(best.vertices - target) > 0.1 * target) {
    const int p = sequence.prefixForTarget(sequence_target);
    std::vector<char> keep = sequence.keepMask(p, nl);
    Extraction ex = extractMesh(graph_, keep);
    const int r = replaceFailedComponents(normalized_, *topology_, graph_, refinement_levels_, &ex);
    const PolygonMeshCheck check = checkPolygonMesh(ex.mesh);
    const int v = budgetCount(ex.mesh, check);
    // Only small parts may stay triangles: a main part that fails (suzanne's
    // head at 500 vertices) is better as quads off the target.
    const int input_vertices =
        static_cast<int>(std::count(ex.vertex_node.begin(), ex.vertex_node.end(), -1));
    if (r > 0 && 4 * input_vertices <= ex.mesh.numVertices() && sameTopologyAsInput(check) &&
        (!best.valid || std::abs(v - target) < std::abs(best.vertices - target))) {
      best.prefix = p;
      best.removed = static_cast<int>(std::count(keep.begin(), keep.end(), 0));
      best.keep = std::move(keep);
      best.vertices = v;
      best.valid = true;
      best.mesh = std::move(ex.mesh);
      best.replaced = r;
    }
  }
  return best;
}

void Pipeline::extractForTarget(int target) {
  const auto start = Clock::now();
  progress("extraction", 0.0);
  ExtractionChoice best = chooseExtraction(sequence_, target);
  // Prefixes near a low target can all break a cell (the bunny's holes at 500
  // vertices: every prefix below ~900 does): then the same greedy order with
  // every removal checked by an extraction, as the uniform mode runs it, so
  // that each of its prefixes is valid. Computed once per sequence; a
  // retarget decides the same way, so it still gives a fresh run's mesh.
  // (Only where a prefix on the far side of the answer exists: tiny meshes
  // whose every prefix stays above the target gain nothing from it.)
  const std::vector<int>& counts = sequence_.vertex_count;
  const int best_sequence_count = best.mesh.numVertices();  // what the counts estimate
  const bool far_side_exists =
      !counts.empty() && (best.vertices > target ? *std::min_element(counts.begin(), counts.end()) <
                                                       best_sequence_count
                                                 : counts.front() > best_sequence_count);
  // Parts left as triangles are not a reason: no line set closes them.
  const bool misses =
      !best.valid || (std::abs(best.vertices - target) > 0.1 * target && far_side_exists);
  if (misses && !elimination_options_.accept && !graph_.lines.empty()) {
    if (!checked_sequence_) {
      EliminationOptions eo = elimination_options_;
      eo.accept = checkedRemovals();
      // Its progress is the extraction stage's (and lets a run be cancelled meanwhile).
      checked_sequence_ =
          eliminateLines(graph_, eo, [this](double f) { progress("extraction", 0.9 * f); });
    }
    ExtractionChoice checked = chooseExtraction(*checked_sequence_, target);
    if (betterAnswer({checked.valid, checked.replaced, checked.vertices},
                     {best.valid, best.replaced, best.vertices}, target))
      best = std::move(checked);
  }
  // Last resort (no line set closes into the input's topology, e.g. a genus-100
  // plate or 1000 tiny spheres): the input triangles, never an invalid mesh.
  if (!best.valid) best.mesh = toPolygonMesh(normalized_);
  extraction_valid_ = best.valid;
  kept_lines_ = best.keep;
  stats_.eliminated_lines = best.removed;
  result_ = std::move(best.mesh);
  splitResultIntoQuads(best.valid);
  for (Vec3& p : result_.positions) p = denormalize(p);
  fillOutputStatistics();
  stats_.output.target_vertices = target;
  const int v = result_.numVertices();
  stats_.output.target_reached = std::abs(v - target) <= 0.05 * target;
  stats_.output.note.clear();
  if (!best.valid) {
    stats_.output.note =
        "no elimination prefix gave a mesh with the input's topology; input triangles returned";
    if (options_.quads_only) stats_.output.note += " (not split into quads)";
  } else if (best.replaced > 0) {
    stats_.output.note = std::to_string(best.replaced) +
                         " component(s) too small or too holed for the dense lines kept as input "
                         "triangles" +
                         (options_.quads_only ? " (split into quads)" : "");
  } else if (!stats_.output.target_reached) {
    const int dense_vertices = sequence_.vertex_count.empty() ? 0 : sequence_.vertex_count.front();
    stats_.output.note =
        v < target && best.removed == 0
            ? "target not reachable: the dense lines give only " + std::to_string(v) + " vertices"
            : "target vertex count not reached within 5% (got " + std::to_string(v) + ", dense " +
                  std::to_string(dense_vertices) + ")";
  }
  stats_.timings_ms["extraction"] = elapsedMs(start);
  progress("extraction", 1.0);
}

void Pipeline::retarget(int target_vertices, bool with_metrics) {
  if (!loaded() || graph_.nodes.empty()) throw InvalidInputError("retarget needs a remeshed model");
  if (options_.mode == RemeshMode::Uniform) {
    RemeshOptions options = options_;
    options.target_vertices = target_vertices;
    remesh(options);
    return;
  }
  const auto start = Clock::now();
  extractForTarget(std::max(target_vertices, 4));
  if (with_metrics)
    measure();
  else
    measureMeshOnly();
  stats_.timings_ms["retarget"] = elapsedMs(start);
  stats_.peak_memory_mb = peakMemoryMb();
}

int Pipeline::budgetCount(const PolygonMesh& mesh, const PolygonMeshCheck& check) const {
  // Extracted meshes reference every vertex: V + E + F is the split's count.
  return options_.quads_only ? mesh.numVertices() + check.edges + check.faces : mesh.numVertices();
}

int Pipeline::budgetCount(const PolygonMesh& mesh) const {
  return options_.quads_only ? quadSplitVertexCount(mesh) : mesh.numVertices();
}

int Pipeline::quadDominantTarget(int target) const {
  if (!options_.quads_only) return target;
  // A closed quad mesh has F = V − χ and E = 2F: V + E + F = 4V − 3χ.
  return std::max(4, (target + 3 * stats_.input.euler_characteristic + 2) / 4);
}

void Pipeline::splitResultIntoQuads(bool valid) {
  // The input triangles of a failed run stay as they are (the note says so).
  stats_.output.quads_only = options_.quads_only && valid;
  if (!stats_.output.quads_only) return;
  QuadSplitOptions split;
  split.surface = &normalized_;
  split.surface_tree = &inputTree();
  result_ = splitIntoQuads(result_, split);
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
  return takeOrBuild(star_index_, star_index_task_, [this] { return StarIndex(*topology_); });
}

DenseLinesOptions Pipeline::denseOptions() {
  DenseLinesOptions options;
  options.pgp.star_index = &starIndex();
  return options;
}

void Pipeline::startStarIndex() {
  // Connectivity only, and the field's solves leave the second core idle.
  startAhead(star_index_, star_index_task_, [this] { return StarIndex(*topology_); });
}

void Pipeline::computeField(const RemeshOptions& options) {
  auto start = Clock::now();
  progress("curvature", 0.0);
  if (!topology_) topology_.emplace(normalized_);
  startStarIndex();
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
