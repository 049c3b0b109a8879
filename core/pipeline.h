// The staged remeshing pipeline (DESIGN.md §1) shared by the command-line
// tool and the WASM module. Each stage keeps its result so a caller can show
// it, and later stages can be re-run without the earlier ones (retargeting).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <optional>
#include <string>
#include <vector>

#include "clean.h"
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

namespace aq {

enum class RemeshMode { Anisotropic, Uniform };

struct RemeshOptions {
  int target_vertices = 2000;  // output vertex budget
  double spacing = 0.0;        // dense line spacing / diagonal; 0 = automatic
  RemeshMode mode = RemeshMode::Anisotropic;
  double alpha_n = 0.8;        // weight of the normal-variation term (paper §III)
  double alpha_v = 0.2;        // weight of the volume term
  double max_aspect = 16.0;    // elimination guard: longest face side / shortest
  double dense_factor = 4.0;   // anisotropic: dense lines have this × the budget's vertices
  // Every face of the result split into quads (quad_split.h), new points on
  // the input surface; target_vertices counts the split mesh (V + E + F of
  // the quad-dominant one, about 4 × its vertices).
  bool quads_only = false;
  CleanOptions clean;          // repair tolerances
  CurvatureOptions curvature;  // principal curvature estimate
  CrossFieldOptions field;     // smooth curvature-aligned cross field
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
  /// kept elimination sequence (no earlier stage re-runs); a uniform result
  /// is remeshed again. Throws InvalidInputError before remesh().
  /// with_metrics = false is the slider's fast path: the two-sided distance
  /// and the alignment (90 % of a retarget at 100k triangles) are skipped,
  /// statistics().metrics_pending is set and error / alignment read 0 until
  /// measure() runs; the mesh quality counts (quads, valences, angles) are
  /// always filled.
  void retarget(int target_vertices, bool with_metrics = true);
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

  /// Connectivity, principal curvature and cross field of normalizedMesh()
  /// (computed by remesh(); topology() throws InvalidInputError before).
  const Topology& topology() const;
  const PrincipalCurvature& curvature() const { return curvature_; }
  const CrossField& crossField() const { return field_; }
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
  void progress(const std::string& stage, double fraction);
  void finishLoad(const TriangleMesh& soup, const CleanOptions& clean_options);
  void fillOutputStatistics();
  void computeField(const RemeshOptions& options);
  /// Dense stage + extraction with a spacing search for about
  /// options.target_vertices vertices (or options.spacing when given).
  void remeshUniform(const RemeshOptions& options);
  /// Whether an extracted mesh has the input's topology (manifold, oriented,
  /// same components, boundary loops and Euler characteristic).
  bool sameTopologyAsInput(const PolygonMeshCheck& check) const;
  /// Dense lines at a spacing a few times finer than the target needs, then
  /// the greedy elimination (paper §III), then extractForTarget().
  /// uniform_lines: remove the densest lines first instead of by E(L) (the
  /// uniform mode's fallback, see remeshUniform).
  void remeshAnisotropic(const RemeshOptions& options, bool uniform_lines = false);
  /// The valid extraction of an elimination prefix closest to `target` vertices.
  void extractForTarget(int target);
  /// The best extraction of a sequence for the target (prefix search, local
  /// refinement, components as input triangles); changes no state.
  struct ExtractionChoice {
    int prefix = -1;
    std::vector<char> keep;
    int removed = 0;
    int vertices = 0;
    bool valid = false;
    int replaced = 0;  // components left as input triangles
    PolygonMesh mesh;
  };
  ExtractionChoice chooseExtraction(const EliminationSequence& sequence, int target);
  /// An elimination `accept` that refuses removals whose extraction loses
  /// the input's topology (bounded number of checks).
  std::function<bool(const std::vector<char>&)> checkedRemovals() const;
  /// sequence_ from eliminateLines with these options (kept for the checked fallback).
  void runElimination(const EliminationOptions& options, const std::function<void(double)>& report);
  /// --quads-only: the count the budget applies to (V + E + F of the
  /// quad-dominant mesh, else V), from a mesh and its check.
  int budgetCount(const PolygonMesh& mesh, const PolygonMeshCheck& check) const;
  int budgetCount(const PolygonMesh& mesh) const;
  /// The quad-dominant vertex count whose split has about `target` vertices
  /// (4V − 3χ for a closed quad mesh); `target` itself without --quads-only.
  int quadDominantTarget(int target) const;
  /// Splits result_ (normalized units) into quads with --quads-only when it
  /// is a valid extraction (not the input-triangle fallback).
  void splitResultIntoQuads(bool valid);
  /// result_ in the normalized units the metrics use.
  PolygonMesh normalizedResult() const;
  /// Two-sided Hausdorff distance of result_ to the input, relative to the diagonal.
  double resultHausdorff();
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
  Statistics stats_;
  std::optional<Topology> topology_;  // of normalized_
  PrincipalCurvature curvature_;
  CrossField field_;
  LineGraph graph_;               // dense lines (normalized units)
  std::vector<char> kept_lines_;  // per line of graph_: kept in result_
  // Uniform parts meshed at a finer spacing: graph_'s lines there are not
  // shown (hidden_lines_, per line of graph_ or empty), the finer ones are.
  std::vector<char> hidden_lines_;
  std::vector<DenseLine> fine_lines_;
  bool extraction_valid_ = false;           // the last extractForTarget found a valid line set
  int refinement_levels_ = 0;               // subdivisions of the mesh graph_ was traced on
  EliminationSequence sequence_;            // greedy order of the last anisotropic run
  EliminationOptions elimination_options_;  // its options
  // The same order with every removal checked (extractForTarget's fallback
  // where the prefixes near a target break cells), computed when first needed.
  std::optional<EliminationSequence> checked_sequence_;
  RemeshOptions options_;               // options of the last remesh()
  std::optional<AabbTree> input_tree_;  // over normalized_, built once per load
  // Natively the tree is built on a second thread (startInputTree) while the
  // lines are eliminated; inputTree() takes it. The task reads normalized_: joined before it
  // changes.
  std::future<AabbTree> input_tree_task_;
  const AabbTree& inputTree();
  void startInputTree();
  // The parameterization's star index of topology_ (pgp.h), built once per
  // load: natively on a second thread while the field is computed
  // (startStarIndex), joined by starIndex(). The task reads topology_.
  std::optional<StarIndex> star_index_;
  std::future<StarIndex> star_index_task_;
  const StarIndex& starIndex();
  void startStarIndex();
  /// The dense lines' options: the defaults with starIndex().
  DenseLinesOptions denseOptions();
  QualityReport quality_;
};

/// The vertex budget the anisotropic dense lines are sized for: the smallest
/// power of two >= target (at least 2048). Targets in one bucket share their
/// dense lines and elimination sequence, so retargeting among them is exact.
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
