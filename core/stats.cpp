#include "stats.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#ifdef __EMSCRIPTEN__
#include <emscripten/heap.h>
#endif

namespace aq {

std::string Statistics::toJson(int indent) const {
  using nlohmann::json;
  const RepairReport& r = input.repairs;
  json j;
  j["input"] = {{"vertices", input.vertices},
                {"faces", input.faces},
                {"components", input.components},
                {"boundary_loops", input.boundary_loops},
                {"euler_characteristic", input.euler_characteristic},
                {"raw_vertices", input.raw_vertices},
                {"raw_faces", input.raw_faces},
                {"creases",
                 {{"count", input.creases},
                  {"length", input.crease_length},
                  {"corners", input.crease_corners},
                  {"marked_edges", input.marked_edges}}},
                {"repairs",
                 {{"welded_vertices", r.welded_vertices},
                  {"degenerate_faces", r.degenerate_faces},
                  {"duplicate_faces", r.duplicate_faces},
                  {"nonmanifold_edges", r.nonmanifold_edges},
                  {"nonmanifold_faces_dropped", r.nonmanifold_faces_dropped},
                  {"split_vertices", r.split_vertices},
                  {"flipped_faces", r.flipped_faces},
                  {"unreferenced_vertices", r.unreferenced_vertices}}}};
  j["dense"] = {{"lines", dense.lines},
                {"pieces", dense.pieces},
                {"nodes", dense.nodes},
                {"spacing", dense.spacing},
                {"working_mesh_faces", working_mesh_faces}};
  j["eliminated_lines"] = eliminated_lines;
  j["singularities"] = singularities;
  j["singularity_indices"] = singularity_indices;
  j["mode"] = mode;
  j["output"] = {{"vertices", output.vertices},
                 {"faces", output.faces},
                 {"quads", output.quads},
                 {"triangles", output.triangles},
                 {"other_polygons", output.other_polygons},
                 {"boundary_edges", output.boundary_edges},
                 {"nonmanifold_edges", output.nonmanifold_edges},
                 {"components", output.components},
                 {"boundary_loops", output.boundary_loops},
                 {"euler_characteristic", output.euler_characteristic},
                 {"target_vertices", output.target_vertices},
                 {"target_reached", output.target_reached},
                 {"repaired_cells", output.repaired_cells},
                 {"repaired_area_fraction", output.repaired_area_fraction},
                 {"quads_only", output.quads_only},
                 {"note", output.note}};
  j["error"] = {{"hausdorff", error.hausdorff}, {"mean", error.mean}, {"rms", error.rms}};
  j["metrics_pending"] = metrics_pending;
  j["quality"] = {{"quad_fraction", quality.quad_fraction},
                  {"irregular_vertices", quality.irregular_vertices},
                  {"angle_deviation_deg", quality.angle_deviation_deg},
                  {"min_angle_deg", quality.min_angle_deg},
                  {"alignment_deg", quality.alignment_deg},
                  {"alignment_edges", quality.alignment_edges}};
  if (quality.creases_kept >= 0) j["quality"]["creases_kept"] = quality.creases_kept;
  json t = json::object();
  for (const char* stage : {"load", "clean", "curvature", "cross_field", "parameterization",
                            "tracing", "elimination", "extraction", "metrics", "total"})
    t[stage] = 0.0;
  for (const auto& [stage, ms] : timings_ms) t[stage] = ms;
  j["timings_ms"] = t;
  j["peak_memory_mb"] = peak_memory_mb;
  return j.dump(indent);
}

double peakMemoryMb() {
#ifdef __EMSCRIPTEN__
  return static_cast<double>(emscripten_get_heap_size()) / (1024.0 * 1024.0);
#else
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) {
      std::istringstream in(line.substr(6));
      double kb = 0;
      in >> kb;
      return kb / 1024.0;
    }
  }
  return 0.0;
#endif
}

}  // namespace aq
