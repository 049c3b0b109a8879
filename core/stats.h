// Statistics of a run (DESIGN.md §2 "Statistics JSON"), shared by the CLI
// (--stats) and the WASM API.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "clean.h"

namespace aq {

struct Statistics {
  struct Input {
    int vertices = 0;  // after repair
    int faces = 0;
    int components = 0;
    int boundary_loops = 0;
    int euler_characteristic = 0;
    int raw_vertices = 0;      // as read from the file
    int raw_faces = 0;         // triangles as read (polygons triangulated)
    int creases = 0;           // sharp crease curves (creases.h)
    double crease_length = 0;  // their total length, relative to the diagonal
    int crease_corners = 0;    // where three creases meet or one turns sharply
    int marked_edges = 0;      // edges the file marks as sharp (smoothing groups, split normals)
    RepairReport repairs;
  } input;
  struct Dense {
    int lines = 0;   // whole interior lines
    int pieces = 0;  // the removable pieces they are cut into (lines when not cut)
    int nodes = 0;
    double spacing = 0;  // relative to the bounding-box diagonal
  } dense;
  int eliminated_lines = 0;    // removed pieces (of dense.pieces)
  int working_mesh_faces = 0;  // triangles of the working mesh the lines were traced on
  int singularities = 0;
  std::vector<double> singularity_indices;  // index of each singularity (±1/4, ...)
  struct Output {
    int vertices = 0;
    int faces = 0;
    int quads = 0;
    int triangles = 0;
    int other_polygons = 0;
    int boundary_edges = 0;
    int nonmanifold_edges = 0;
    int components = 0;
    int boundary_loops = 0;
    int euler_characteristic = 0;
    int target_vertices = 0;
    bool target_reached = true;
    int repaired_cells = 0;             // cells that did not close, replaced by triangles
    double repaired_area_fraction = 0;  // their share of the output's area
    bool quads_only = false;            // every face was split into quads (--quads-only)
    std::string note;                   // e.g. why the target could not be reached
  } output;
  struct Error {
    double hausdorff = 0, mean = 0, rms = 0;  // two-sided, relative to the bounding-box diagonal
  } error;
  struct Quality {
    double quad_fraction = 0;        // quads / faces
    int irregular_vertices = 0;      // interior vertices of valence != 4
    double angle_deviation_deg = 0;  // mean |quad corner angle - 90°|
    double min_angle_deg = 0;        // smallest corner angle of any face
    double alignment_deg = 0;        // mean angle of edges to the nearest principal direction
    int alignment_edges = 0;         // edges measured (in anisotropic regions)
    // Share of points along the detected creases within 0.2 % of the
    // diagonal of an output edge; -1 where no crease was detected.
    double creases_kept = -1;
  } quality;
  // The error and alignment are not computed yet (Pipeline::retarget without
  // metrics); they read 0 until Pipeline::measure() runs.
  bool metrics_pending = false;
  std::map<std::string, double> timings_ms;  // per stage + "total"
  double peak_memory_mb = 0;
  std::string mode = "anisotropic";

  std::string toJson(int indent = 2) const;
};

/// Peak resident memory of the process in MiB (VmHWM natively, heap size in wasm).
double peakMemoryMb();

}  // namespace aq
