// Uniform vs anisotropic remeshing at equal vertex budgets (the paper's claim,
// measured): prints a markdown table of vertices, faces, quad fraction,
// Hausdorff and RMS error and time for every model and budget.
//   compare_modes [--budgets 500,1000,2000,4000] [--out table.md] [MODEL ...]
// Without models it uses every .obj in ../shared/models.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "errors.h"
#include "pipeline.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  std::vector<int> budgets = {500, 1000, 2000, 4000};
  std::vector<std::string> models;
  std::string out_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--budgets" && i + 1 < argc) {
      budgets.clear();
      std::stringstream list(argv[++i]);
      for (std::string item; std::getline(list, item, ',');) budgets.push_back(std::stoi(item));
    } else if (a == "--out" && i + 1 < argc) {
      out_path = argv[++i];
    } else {
      models.push_back(a);
    }
  }
  if (models.empty() && fs::exists(AQ_SHARED_MODELS))
    for (const auto& e : fs::directory_iterator(AQ_SHARED_MODELS))
      if (e.path().extension() == ".obj") models.push_back(e.path().string());
  std::sort(models.begin(), models.end());

  std::ostringstream table;
  table << "| model | target | mode | vertices | faces | quads % | Hausdorff | RMS | RMS aniso/uniform | time ms |\n"
        << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& path : models) {
    aq::Pipeline pipeline;
    try {
      pipeline.loadFile(path);
    } catch (const aq::Error& e) {
      std::fprintf(stderr, "%s\n", e.what());
      continue;
    }
    const std::string name = fs::path(path).stem().string();
    for (int budget : budgets) {
      double uniform_rms = 0;
      for (aq::RemeshMode mode : {aq::RemeshMode::Uniform, aq::RemeshMode::Anisotropic}) {
        aq::RemeshOptions options;
        options.target_vertices = budget;
        options.mode = mode;
        const auto start = std::chrono::steady_clock::now();
        try {
          pipeline.remesh(options);
        } catch (const aq::Error& e) {
          std::fprintf(stderr, "%s @%d: %s\n", name.c_str(), budget, e.what());
          continue;
        }
        const double ms = aq::elapsedMs(start);
        const aq::Statistics& s = pipeline.statistics();
        const bool uniform = mode == aq::RemeshMode::Uniform;
        if (uniform) uniform_rms = s.error.rms;
        char row[512];
        std::snprintf(row, sizeof row, "| %s | %d | %s | %d | %d | %.1f | %.5f | %.5f | %s | %.0f |\n", name.c_str(),
                      budget, uniform ? "uniform" : "anisotropic", s.output.vertices, s.output.faces,
                      s.output.faces ? 100.0 * s.output.quads / s.output.faces : 0.0, s.error.hausdorff, s.error.rms,
                      uniform || uniform_rms <= 0 ? "" : std::to_string(s.error.rms / uniform_rms).substr(0, 5).c_str(),
                      ms);
        table << row;
        std::fputs(row, stderr);
      }
    }
  }
  std::fputs(table.str().c_str(), stdout);
  if (!out_path.empty()) std::ofstream(out_path) << table.str();
  return 0;
}
