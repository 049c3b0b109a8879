// Robustness to a scan's noise (issue 15: noise smaller than a cell never
// creates a singularity). Each model is refined by midpoint subdivision to at
// least 60k triangles (so that the noise is finer than its edges), then every
// coordinate gets Gaussian noise of σ = the given fractions of the bounding
// box's diagonal (seeded), and both modes remesh it. Prints a markdown table:
// singularities, vertices, quads, repaired area, RMS and Hausdorff distance to
// the noisy input (relative to the diagonal), whether the output has the
// input's topology (parts, Euler characteristic, boundary loops), time.
//   noise_sweep [--budgets 1000,2000] [--noise 0,0.001,0.003] [MODEL ...]
// Without models: spot, stanford-bunny and kitten of ../shared/models.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "clean.h"
#include "errors.h"
#include "io.h"
#include "pipeline.h"
#include "shapes.h"

namespace fs = std::filesystem;

namespace {

std::vector<double> numberList(const char* text) {
  std::vector<double> out;
  std::stringstream list(text);
  for (std::string item; std::getline(list, item, ',');) out.push_back(std::stod(item));
  return out;
}

aq::TriangleMesh withNoise(aq::TriangleMesh mesh, double sigma) {
  std::mt19937 rng(1);
  std::normal_distribution<double> gauss(0.0, sigma);
  for (aq::Vec3& p : mesh.positions) p += aq::Vec3(gauss(rng), gauss(rng), gauss(rng));
  return mesh;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> budgets = {1000, 2000}, noise = {0.0, 0.001, 0.003};
  std::vector<std::string> models;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--budgets" && i + 1 < argc)
      budgets = numberList(argv[++i]);
    else if (a == "--noise" && i + 1 < argc)
      noise = numberList(argv[++i]);
    else
      models.push_back(a);
  }
  if (models.empty())
    for (const char* name : {"spot.obj", "stanford-bunny.obj", "kitten.obj"})
      if (fs::exists(fs::path(AQ_SHARED_MODELS) / name))
        models.push_back((fs::path(AQ_SHARED_MODELS) / name).string());
  std::printf(
      "| model | triangles | noise σ | mode | target | singularities | vertices | quads %% | "
      "repaired area | RMS | Hausdorff | topology | time ms "
      "|\n|---|---|---|---|---|---|---|---|---|---|"
      "---|---|---|\n");
  for (const std::string& path : models) {
    aq::TriangleMesh mesh;
    try {
      mesh = aq::clean(aq::readMeshFile(path));
    } catch (const aq::Error& e) {
      std::fprintf(stderr, "%s\n", e.what());
      continue;
    }
    while (mesh.numFaces() < 60000) mesh = aq::shapes::subdivide(mesh);
    aq::Vec3 lo = mesh.positions[0], hi = lo;
    for (const aq::Vec3& p : mesh.positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const double diagonal = (hi - lo).norm();
    const std::string name = fs::path(path).stem().string();
    for (const double sigma : noise) {
      aq::Pipeline pipeline;
      pipeline.loadSoup(withNoise(mesh, sigma * diagonal), name);
      for (const aq::RemeshMode mode : {aq::RemeshMode::Anisotropic, aq::RemeshMode::Uniform}) {
        for (const double budget : budgets) {
          aq::RemeshOptions options;
          options.mode = mode;
          options.target_vertices = static_cast<int>(budget);
          const auto start = std::chrono::steady_clock::now();
          try {
            pipeline.remesh(options);
          } catch (const aq::Error& e) {
            std::fprintf(stderr, "%s σ %g @%g: %s\n", name.c_str(), sigma, budget, e.what());
            continue;
          }
          const double ms = aq::elapsedMs(start);
          const aq::Statistics& s = pipeline.statistics();
          const bool same_topology =
              s.output.components == s.input.components &&
              s.output.euler_characteristic == s.input.euler_characteristic &&
              s.output.boundary_loops == s.input.boundary_loops && s.output.nonmanifold_edges == 0;
          std::printf(
              "| %s | %d | %g %% | %s | %d | %d | %d | %.1f | %.3f | %.5f | %.4f | %s | %.0f |\n",
              name.c_str(), mesh.numFaces(), 100 * sigma,
              mode == aq::RemeshMode::Uniform ? "uniform" : "anisotropic", options.target_vertices,
              s.singularities, s.output.vertices,
              s.output.faces ? 100.0 * s.output.quads / s.output.faces : 0.0,
              s.output.repaired_area_fraction, s.error.rms, s.error.hausdorff,
              same_topology ? "same" : "CHANGED", ms);
          std::fflush(stdout);
        }
      }
    }
  }
}
