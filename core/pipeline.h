// The staged remeshing pipeline (DESIGN.md §1) shared by the command-line
// tool and the WASM module. Each stage keeps its result so a caller can show
// it, and later stages can be re-run without the earlier ones (retargeting).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cell_repair.h"
#include "clean.h"
#include "creases.h"
#include "cross_field.h"
#include "curvature.h"
#include "elimination.h"
#include "extract.h"
#include "io.h"
#include "lines.h"
#include "mesh.h"
#include "metrics.h"
#include "stats.h"
#include "topology.h"
#include "working_mesh.h"

namespace aq {

enum class RemeshMode { Anisotropic, Uniform };

struct RemeshOptions {
  int target_vertices = 2000;  // output vertex budget
  double spacing = 0.0;        // dense line spacing / diagonal; 0 = automatic
  RemeshMode mode = RemeshMode::Anisotropic;
  double alpha_n = 0.5;       // weight of the normal-variation term (paper §III; default 0.5)
  double alpha_v = 0.5;       // weight of the volume term (default 0.5)
  double max_aspect = 16.0;   // elimination guard: longest face side / shortest
  double dense_factor = 4.0;  // anisotropic: dense lines have this × the budget's vertices
  // Anisotropic: the elimination removes pieces of the dense lines about
  // this many spacings of a uniform mesh of the bucket's size long
  // (cutLinesIntoPieces, lines.h), not whole lines; 0 = whole lines. Default 16.
  double line_piece_length = 16.0;
  // The same with quads_only, one elimination per length, and the
  // extraction whose pure quads lie nearest the input is kept. Pure quads
  // join the odd faces by midpoints, so they need a deeper prefix; shorter
  // pieces give it more to choose from, and which prefix pays varies from
  // row to row with where the lines are cut: over the 63 anisotropic rows of
  // the real meshes, rows within 10 % of the quad-dominant RMS at 10, 11,
  // 12, 14, 16 alone 56, 56, 60, 55, 54; the best of 10 and 16 61, of 10, 12
  // and 16 63, RMS geometric mean 1.020 (10 alone) -> 0.991 (BENCHMARKS.md,
  // sessions 23 and 29). The first is the best alone: where its repairs are
  // too costly to try the others (Pipeline::extractForTarget), it stands.
  // Default {12, 10, 16}.
  std::vector<double> quads_only_piece_lengths = {12.0, 10.0, 16.0};
  // Anisotropic: the price of joining bent cells in the elimination, per
  // dense arc length of their distance from a plane
  // (EliminationOptions::bulge_cost); 0 = none. Default 0.15.
  double bulge_cost = 0.15;
  // The working mesh (working_mesh.h) resolves the dense spacing s: its edges
  // are at most m·s/2, with m the smallest of 1…4 that keeps it within this
  // many triangles (the parameterization then runs at m·s and multiplies its
  // frequency). Never coarser than the input.
  int working_max_faces = 120000;  // default 120k
  // The cross field's scale ℓ (CrossFieldOptions::scale) in line spacings:
  // uniform, the spacing of a uniform mesh of the target's size; anisotropic,
  // the geometric mean of the bucket's and the dense lines' automatic
  // spacing (the bucket's / dense_factor^¼).
  // Curvature noise below it creates no singularity.
  double field_scale = 1.0;  // default 1
  // Every face of the result split into quads (quad_split.h), new points on
  // the input surface; target_vertices counts the split mesh (V + E + F of
  // the quad-dominant one, about 4 × its vertices).
  bool quads_only = false;
  CleanOptions clean;  // repair tolerances
  // Sharp creases kept as lines (creases.h). Off by default in this release
  // (angle 0); --crease-angle 35 turns them on.
  CreaseOptions creases = {0.0};
  CurvatureOptions curvature;  // principal curvature estimate
  CrossFieldOptions field;     // smooth curvature-aligned cross field (scale set from field_scale)
  // Local repair of cells that do not close and of raised faces; the fields
  // left at their defaults (target_edge 0, max_height 0, max_deviation
  // unbounded) take the output's edge: 1, 0.75 and 0.5 of it.
  CellRepairOptions repair;
  LoadLimits limits;           // input size limits
  // The reported metrics' sampling (20000 area samples per side by default);
  // it changes the figures' precision, never the mesh.
  QualityOptions quality;
};

/// Called with a stage name and a fraction in [0, 1]; return false to cancel.
using ProgressCallback = std::function<bool(const std::string& stage, double fraction)>;

class Pipeline {
 public:
  explicit Pipeline(ProgressCallback progress = {});

  /// load + clean + normalize from file bytes. Throws InvalidInputError etc.
  void load(const std::vector<uint8_t>& bytes, MeshFormat format, const std::string& name,
            const ResourceResolver& resolver = {}, const LoadLimits& limits = {},
            const CleanOptions& clean_options = {});
  /// load + clean + normalize from a file on disk.
  void loadFile(const std::string& path, const LoadLimits& limits = {},
                const CleanOptions& clean_options = {});
  /// clean + normalize an in-memory soup.
  void loadSoup(const TriangleMesh& soup, const std::string& name,
                const CleanOptions& clean_options = {});

  /// Runs every stage after load for these options.
  void remesh(const RemeshOptions& options);
  /// Re-extracts the anisotropic result for another vertex budget from the
  /// kept elimination sequence (no earlier stage re-runs) when the budget is
  /// in the same bucket (denseBucket); otherwise, and for a uniform result,
  /// remeshes. Throws InvalidInputError before remesh().
  /// with_metrics = false is the slider's fast path: the two-sided distance
  /// and the alignment (90 % of a retarget at 100k triangles) are skipped,
  /// statistics().metrics_pending is set and error / alignment read 0 until
  /// measure() runs; the mesh quality counts (quads, valences, angles) are
  /// always filled.
  /// Returns true where it remeshed (the field and dense lines changed too).
  bool retarget(int target_vertices, bool with_metrics = true);
  /// The metrics stage: two-sided error, quad quality, alignment of the
  /// current result (run by remesh() and retarget(); again after a
  /// retarget without metrics). Clears statistics().metrics_pending.
  void measure();
  /// The greedy elimination order of the last anisotropic run.
  const EliminationSequence& eliminationSequence() const { return sequence_; }
  /// Quality of the current result (distance, quad quality, alignment).
  const QualityReport& quality() const { return quality_; }

  bool loaded() const { return !mesh_.triangles.empty(); }
  /// The repaired input in its original units.
  const TriangleMesh& inputMesh() const { return mesh_; }
  /// The repaired input scaled to unit bounding-box diagonal, centred at the origin.
  const TriangleMesh& normalizedMesh() const { return normalized_; }
  /// The result in the input's original units.
  const PolygonMesh& result() const { return result_; }
  const Statistics& statistics() const { return stats_; }

  /// Connectivity of normalizedMesh() (computed by remesh(); throws
  /// InvalidInputError before) and its principal curvature (for the metrics).
  const Topology& topology() const;
  const PrincipalCurvature& curvature() const { return curvature_; }
  /// The working mesh the field and lines live on (normalized units): the
  /// input with its long edges split (working_mesh.h), and its cross field.
  const WorkingMesh& workingMesh() const { return working_; }
  const CrossField& crossField() const { return field_; }
  /// Where the field's singularities are (centroids of their working
  /// triangles, input units) and their indices.
  std::vector<std::pair<Vec3, double>> singularityPositions() const;
  /// The sharp creases of normalizedMesh() (computed by remesh()).
  const Creases& creases() const { return creases_; }
  /// Crease curves as polylines in input units (one group, "creases").
  std::vector<PolylineGroup> creasePolylines() const;
  /// Per face of result(): whether it is a repaired cell's triangle.
  const std::vector<char>& repairedFaces() const { return repaired_faces_; }
  /// Dense lines and their intersection graph in normalized units (after
  /// remesh()), and the mask of the lines the result keeps.
  const LineGraph& denseLines() const { return graph_; }
  const std::vector<char>& keptLines() const { return kept_lines_; }

  /// Dense curvature lines for inspection, in input units: one group per
  /// family and kept/removed state (empty before the tracing stage).
  std::vector<PolylineGroup> linePolylines() const;
  /// The cross field as short segments per vertex, in input units (empty
  /// before the cross-field stage).
  std::vector<PolylineGroup> fieldPolylines() const;

  /// Maps a normalized point back to input units.
  Vec3 denormalize(const Vec3& p) const { return p * scale_ + center_; }

 private:
  void remesh(const RemeshOptions& options, bool with_metrics);
  void progress(const std::string& stage, double fraction) const;
  void finishLoad(const TriangleMesh& soup, const CleanOptions& clean_options,
                  const std::vector<std::array<Vec3, 2>>& marked_edges = {});
  void fillOutputStatistics();
  /// The working mesh for dense lines down to `spacing`, its curvature and
  /// cross field at scale `field_scale` (normalized units); the input's
  /// curvature for the metrics. Creases are detected at half output_spacing
  /// (CreaseOptions::scale, unless options set it); `output_factor` is the
  /// output's spacing over the dense lines' (denseOptions).
  void computeField(const RemeshOptions& options, double spacing, double field_scale,
                    double output_spacing, double output_factor = 1.0);
  /// Dense lines at the spacing that gives about options.target_vertices
  /// vertices (or at options.spacing), extracted and repaired.
  void remeshUniform(const RemeshOptions& options);
  /// Dense lines a few times finer than the target needs, then the greedy
  /// elimination (paper §III), then extractForTarget().
  void remeshAnisotropic(const RemeshOptions& options);
  /// Whether an extracted mesh has the input's topology (manifold, oriented,
  /// same components, boundary loops and Euler characteristic).
  bool sameTopologyAsInput(const PolygonMeshCheck& check) const;
  /// The mesh of the lines kept by `keep` (empty: all): extraction, local
  /// repair of the cells that do not close, and the input triangles of parts
  /// no line set closes. Changes no state.
  struct Candidate {
    std::vector<char> keep;
    Extraction extraction;
    int vertices = 0;
    int removed = 0;     // lines removed
    bool valid = false;  // the input's topology
    int repaired_cells = 0;
    double repaired_area = 0;
    // With --quads-only, once measured (pureQuadError): the pure quads of the
    // extraction (normalized units), their repaired flags and their error;
    // the result reuses them.
    PolygonMesh pure_quads;
    std::vector<char> pure_quad_flags;
    double pure_quad_error = -1;  // -1: not measured
    int replaced = 0;           // parts left as input triangles
    long long repair_work = 0;  // what its repair cost (CellRepairReport::work)
  };
  Candidate extractCandidate(std::vector<char> keep) const;
  /// The same from an extraction made with record_cells.
  Candidate repairCandidate(Extraction extraction, std::vector<char> keep) const;
  /// Collapses the cell sides much shorter than the output's edge where that
  /// makes quads (short_edges.h); crease-line vertices stay.
  void collapseShortCellSides(Extraction* extraction) const;
  /// graph_ and what it was traced on; its dense cells' defects.
  void installGraph(DenseLines&& dense);
  /// The installed graph with what installGraph derived from it, to keep aside and put back
  /// (the uniform spacing search keeps its best try without deriving it again);
  /// installGraph derives one and puts it in with restoreGraph.
  struct InstalledGraph {
    LineGraph graph;
    const TriangleMesh* mesh = nullptr;
    const Topology* topology = nullptr;
    std::vector<int> input_face;
    Extraction dense_extraction;
    CellDefects defects;
  };
  InstalledGraph takeGraph();
  void restoreGraph(InstalledGraph&& installed);
  /// One spacing search of remeshUniform over `builder`'s lines: its best
  /// try, kept aside, and what its stages took. Progress runs from
  /// progress_from to progress_to.
  struct UniformSearch {
    Candidate best;
    InstalledGraph graph;
    double spacing = 0;
    double ms_param = 0, ms_trace = 0, ms_extract = 0;
  };
  UniformSearch searchUniformSpacing(DenseLineBuilder& builder, const RemeshOptions& options,
                                     double spacing0, int target, double progress_from,
                                     double progress_to);
  /// makePureQuads of a normalized mesh, new points on the input (the result's split).
  PolygonMesh pureQuadsOnInput(const PolygonMesh& mesh, std::vector<char>* flags);
  /// The two-sided RMS distance (sampled coarsely) of a candidate's pure
  /// quads from the input, the pure quads kept in the candidate: both modes'
  /// pure quads choose by it.
  double pureQuadError(Candidate* candidate);
  /// Whether candidate a's pure quads answer the target better than b's: the
  /// input's topology, the budget's tolerance and fewer parts left as
  /// triangles first, then their error (pureQuadError, measured once per candidate).
  bool betterPureQuads(Candidate* a, Candidate* b, int target);
  /// The bound on the repairs' work of one search for a target
  /// (CellRepairReport::work): kAffordableRepairMeshes working meshes.
  long long affordableRepairWork() const;
  /// Makes elimination slot `index` the installed one.
  void installElimination(int index);
  /// No elimination kept (a new mesh, or the uniform mode, which has none).
  void forgetEliminations();
  /// The valid extraction of an elimination prefix closest to `target`
  /// vertices, the repairs coarsened where they hold the excess; sets
  /// repair_edge_ to the edge it took.
  Candidate bestExtraction(int target);
  /// bestExtraction of the installed elimination, or of the best of the
  /// pure quads' ones (installed), as the result.
  void extractForTarget(int target);
  /// The best candidate of the sequence for the target (prefix search and
  /// local refinement); changes no state.
  /// `start`: the prefix to try first (-1: the one whose lines' count is the target).
  Candidate chooseExtraction(int target, int start = -1) const;
  /// Installs a candidate as the result (input units, statistics).
  void setResult(Candidate&& best, int target);
  /// Why the result misses the target (output.note): too few lines, or too many parts, holes
  /// and handles for the budget.
  std::string targetNote(int vertices, int target, const Candidate& best) const;
  /// The count the budget applies to: with --quads-only the vertices of
  /// makePureQuads(mesh) (the quad-dominant ones and the midpoints that join
  /// its odd faces), else V.
  int budgetCount(const PolygonMesh& mesh) const;
  /// Makes result_ (normalized units) pure quads with --quads-only when it
  /// is a valid extraction (not the input-triangle fallback); the repaired
  /// flags follow the pieces. `best`'s pure quads are taken where the choice
  /// made them already.
  void splitResultIntoQuads(Candidate* best);
  /// result_ in the normalized units the metrics use.
  PolygonMesh normalizedResult() const;
  /// Quad counts, valences and corner angles only (cheap).
  void measureMeshOnly();
  double normalizedArea() const;

  ProgressCallback progress_;
  std::string name_;
  TriangleMesh mesh_;
  TriangleMesh normalized_;
  Vec3 center_ = Vec3::Zero();
  double scale_ = 1.0;
  PolygonMesh result_;
  std::vector<char> repaired_faces_;  // per face of result_
  Statistics stats_;
  std::optional<Topology> topology_;  // of normalized_
  Creases creases_;                   // of normalized_, for creases_options_
  std::vector<char>
      working_crease_edges_;  // per edge of working_topology_: on a crease (empty: none)
  CreaseOptions creases_options_;
  std::vector<char> marked_edges_;  // per edge of *topology_: marked sharp by the file
  bool creases_detected_ = false;
  PrincipalCurvature curvature_;  // of normalized_ (metrics)
  // The working mesh, its topology, curvature and field, and what they were
  // built for (reused while the spacing and scale stay the same).
  WorkingMesh working_;
  std::optional<Topology> working_topology_;
  CrossField field_;
  double working_spacing_ = 0, working_field_scale_ = 0;
  RemeshOptions working_options_;
  std::unique_ptr<DenseLineBuilder> builder_;  // over the working mesh; owns refined levels
  LineGraph graph_;                            // dense lines (normalized units)
  const TriangleMesh* graph_mesh_ = nullptr;   // the mesh graph_ was traced on, and its topology
  const Topology* graph_topology_ = nullptr;
  std::vector<int> graph_input_face_;      // per face of *graph_mesh_: the input face
  CellDefects cell_defects_;               // of graph_'s dense cells
  mutable PartReplacements replacements_;  // parts no line set closes, made once per search
  mutable int extraction_candidates_ = 0;  // extracted in this extractForTarget (its progress)
  mutable long long extraction_work_ = 0;  // their repairs' work (CellRepairReport::work)
  double repair_edge_ = 0;                 // repaired cells' edge length: the output spacing
  Extraction dense_extraction_;            // of graph_ with every line (cells recorded)
  std::vector<char> kept_lines_;           // per line of graph_: kept in result_
  EliminationSequence sequence_;           // greedy order of the last anisotropic run
  // The anisotropic pure quads' eliminations, one per piece length
  // (quads_only_piece_lengths): slot installed_elimination_ is installed
  // (graph_, sequence_ and what installGraph derives) and empty here.
  struct Elimination {
    InstalledGraph graph;
    EliminationSequence sequence;
  };
  std::vector<Elimination> eliminations_;
  int installed_elimination_ = 0;
  RemeshOptions options_;                  // options of the last remesh()
  std::optional<AabbTree> input_tree_;     // over normalized_, built once per load
  // Natively the tree is built on a second thread (startInputTree) while the
  // lines are eliminated; inputTree() takes it. The task reads normalized_: joined before it
  // changes.
  std::future<AabbTree> input_tree_task_;
  const AabbTree& inputTree();
  void startInputTree();
  // The parameterization's star index of the working topology (pgp.h),
  // built with it: natively on a second thread while the field is computed
  // (startStarIndex), joined by starIndex(). The task reads working_topology_.
  std::optional<StarIndex> star_index_;
  std::future<StarIndex> star_index_task_;
  const StarIndex& starIndex();
  void startStarIndex();
  /// The dense lines' options: the defaults with starIndex() and the creases;
  /// creases snap, and boundary corners are spaced, over the output's
  /// spacing (`output_factor` times the dense lines').
  DenseLinesOptions denseOptions(double output_factor);
  QualityReport quality_;
};

/// The vertex budget the anisotropic dense lines are sized for: the smallest
/// power of two >= target (at least 512). Targets in one bucket share their
/// dense lines and elimination sequence, so retargeting among them is exact
/// (and a retarget to another bucket remeshes).
int denseBucket(int target_vertices);

/// Estimated peak memory in MB of loading and remeshing `triangles` triangles
/// for `target_vertices` output vertices (measured VmHWM, see the definition).
double estimatePeakMemoryMb(size_t triangles, int target_vertices = 0);
/// Throws ResourceLimitError ("NAME: ... needs about N MB, more than the limit
/// of M MB") when that estimate exceeds limits.max_memory_mb.
void checkMemoryLimit(size_t triangles, int target_vertices, const LoadLimits& limits,
                      const std::string& name);

/// Milliseconds since `start`.
inline double elapsedMs(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace aq
