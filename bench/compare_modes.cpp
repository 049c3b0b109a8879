// Uniform vs anisotropic remeshing at equal vertex budgets (the paper's claim,
// measured): prints a markdown table of vertices, faces, quad fraction,
// Hausdorff and RMS error and time for every model and budget, then a summary
// per elimination weight pair (issue 18: geometric mean of the anisotropic /
// uniform RMS, rows where anisotropic is not better, Hausdorff likewise).
//   compare_modes [--budgets 500,1000,2000,4000] [--weights 0.5:0.5,0.8:0.2]
//                 [--out table.md] [MODEL ...]
// Without models it uses every .obj in ../shared/models; without --weights,
// the default weights only.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "errors.h"
#include "memory.h"
#include "pipeline.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  aq::retainFreedMemory();
  std::vector<int> budgets = {500, 1000, 2000, 4000};
  std::vector<std::string> models;
  std::string out_path;
  const aq::RemeshOptions defaults;
  std::vector<std::pair<double, double>> weights;  // (αn, αv)
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--budgets" && i + 1 < argc) {
      budgets.clear();
      std::stringstream list(argv[++i]);
      for (std::string item; std::getline(list, item, ',');) budgets.push_back(std::stoi(item));
    } else if (a == "--weights" && i + 1 < argc) {
      std::stringstream list(argv[++i]);
      for (std::string item; std::getline(list, item, ',');) {
        const size_t colon = item.find(':');
        if (colon == std::string::npos) {
          std::fprintf(stderr, "--weights: expected AN:AV pairs, got '%s'\n", item.c_str());
          return 1;
        }
        weights.emplace_back(std::stod(item.substr(0, colon)), std::stod(item.substr(colon + 1)));
      }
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
  if (weights.empty()) weights.emplace_back(defaults.alpha_n, defaults.alpha_v);
  struct Summary {
    double log_ratio_sum = 0;
    int rows = 0, not_better = 0, hausdorff_worse = 0;
  };
  std::vector<Summary> summaries(weights.size());

  std::ostringstream table;
  table << "| model | target | mode | vertices | faces | quads % | Hausdorff | RMS | RMS "
           "aniso/uniform | time ms |\n"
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
      double uniform_rms = 0, uniform_hausdorff = 0;
      // The uniform run, then one anisotropic run per weight pair.
      for (int run = -1; run < static_cast<int>(weights.size()); ++run) {
        aq::RemeshOptions options;
        options.target_vertices = budget;
        options.mode = run < 0 ? aq::RemeshMode::Uniform : aq::RemeshMode::Anisotropic;
        if (run >= 0) std::tie(options.alpha_n, options.alpha_v) = weights[run];
        const auto start = std::chrono::steady_clock::now();
        try {
          pipeline.remesh(options);
        } catch (const aq::Error& e) {
          std::fprintf(stderr, "%s @%d: %s\n", name.c_str(), budget, e.what());
          continue;
        }
        const double ms = aq::elapsedMs(start);
        const aq::Statistics& s = pipeline.statistics();
        const bool uniform = run < 0;
        if (uniform) {
          uniform_rms = s.error.rms;
          uniform_hausdorff = s.error.hausdorff;
        } else if (uniform_rms > 0 && s.error.rms > 0) {
          Summary& sum = summaries[run];
          sum.log_ratio_sum += std::log(s.error.rms / uniform_rms);
          ++sum.rows;
          sum.not_better += s.error.rms >= uniform_rms;
          sum.hausdorff_worse += s.error.hausdorff > uniform_hausdorff;
        }
        char mode[64];
        if (uniform)
          std::snprintf(mode, sizeof mode, "uniform");
        else
          std::snprintf(mode, sizeof mode, "anisotropic %.2f:%.2f", options.alpha_n,
                        options.alpha_v);
        char row[512];
        std::snprintf(row, sizeof row,
                      "| %s | %d | %s | %d | %d | %.1f | %.5f | %.5f | %s | %.0f |\n", name.c_str(),
                      budget, mode, s.output.vertices, s.output.faces,
                      s.output.faces ? 100.0 * s.output.quads / s.output.faces : 0.0,
                      s.error.hausdorff, s.error.rms,
                      uniform || uniform_rms <= 0
                          ? ""
                          : std::to_string(s.error.rms / uniform_rms).substr(0, 5).c_str(),
                      ms);
        table << row;
        std::fputs(row, stderr);
      }
    }
  }
  table << "\n| αn : αv | rows | geometric mean RMS aniso/uniform | aniso RMS ≥ uniform | aniso "
           "Hausdorff > uniform |\n"
        << "|---|---|---|---|---|\n";
  for (size_t w = 0; w < weights.size(); ++w) {
    const Summary& sum = summaries[w];
    char row[256];
    std::snprintf(row, sizeof row, "| %.2f : %.2f | %d | %.3f | %d | %d |\n", weights[w].first,
                  weights[w].second, sum.rows,
                  sum.rows ? std::exp(sum.log_ratio_sum / sum.rows) : 0.0, sum.not_better,
                  sum.hausdorff_worse);
    table << row;
  }
  std::fputs(table.str().c_str(), stdout);
  if (!out_path.empty()) std::ofstream(out_path) << table.str();
  return 0;
}
