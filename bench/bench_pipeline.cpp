// Whole-pipeline benchmark (issue 9, issue 5's timing goals): per-stage wall
// time (min / median / max of N runs), user + system CPU time, peak memory
// (VmHWM) and output counts, to ~2000 vertices, on the real models of
// ../shared/models (anisotropic and uniform) and on generated large inputs
// (tori / an ellipsoid of about 100k, 300k and, with --huge, 1M triangles);
// plus the retargeting time (remesh once, then retarget(1000), retarget(3000)).
//
// Every input runs in a fresh child process (this binary re-executed with
// --child) so that each VmHWM is that input's own high-water mark. CPU time is
// reported next to wall time because it is far less sensitive to other work
// on a shared machine (the pipeline is single-threaded: CPU ≈ wall when idle).
//
//   bench_pipeline [--runs N] [--target N] [--models all|none|a,b,..] [--no-uniform]
//   [--no-generated]
//                  [--generated torus-100k,ellipsoid-330k,torus-1m] [--huge] [--quick]
//                  [--json FILE] [--md FILE] [--from-json FILE (re-render its tables)]
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "errors.h"
#include "memory.h"
#include "pipeline.h"
#include "shapes.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

const char* const kStages[] = {
    "load",    "clean",       "curvature",  "cross_field", "parameterization",
    "tracing", "elimination", "extraction", "metrics",     "total"};

double cpuMs() {  // user + system CPU time of this process
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

// CPU time per stage from the pipeline's progress calls: a call with fraction
// 0 starts a stage (the time since the last call belongs to the previous one),
// any other call ends a piece of work of its stage. Parameterization and
// tracing interleave (one DenseLineBuilder::build does both), so only their
// sum is meaningful.
struct StageCpu {
  std::map<std::string, double> ms;
  std::string current = "load";
  double last = cpuMs();
  bool operator()(const std::string& stage, double fraction) {
    const double now = cpuMs();
    ms[fraction <= 0 && stage != current ? current : stage] += now - last;
    current = stage;
    last = now;
    return true;
  }
};

const char* const kCpuStages[] = {"load",          "clean",       "curvature",  "cross_field",
                                  "param+tracing", "elimination", "extraction", "metrics"};

json summary(std::vector<double> v) {
  if (v.empty()) return json{{"min", 0}, {"median", 0}, {"max", 0}};
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  const double median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  return json{{"min", v.front()}, {"median", median}, {"max", v.back()}};
}

// A generated input: name -> soup. Sizes are the triangle counts in the name.
aq::TriangleMesh generated(const std::string& name) {
  if (name == "torus-100k") return aq::shapes::torus(1.0, 0.35, 316, 158);        // 99,856
  if (name == "ellipsoid-330k") return aq::shapes::ellipsoid(1.0, 0.6, 0.35, 7);  // 327,680
  if (name == "torus-1m") return aq::shapes::torus(1.0, 0.35, 1000, 500);         // 1,000,000
  throw aq::InvalidInputError("unknown generated input " + name);
}

// The child: runs one input `runs` times and prints one JSON object on stdout.
int runChild(const std::string& spec, int runs, int target, int retarget_runs) {
  // spec = "model:MODE:PATH" or "shape:MODE:NAME"
  const size_t a = spec.find(':'), b = spec.find(':', a + 1);
  const std::string kind = spec.substr(0, a), mode = spec.substr(a + 1, b - a - 1),
                    what = spec.substr(b + 1);
  aq::RemeshOptions options;
  options.target_vertices = target;
  options.mode = mode == "uniform" ? aq::RemeshMode::Uniform : aq::RemeshMode::Anisotropic;
  aq::TriangleMesh soup;
  if (kind == "shape") soup = generated(what);
  const std::string name = kind == "shape" ? what : fs::path(what).stem().string();

  std::map<std::string, std::vector<double>> stages, stage_cpu;
  std::vector<double> wall, cpu;
  json out{{"name", name}, {"kind", kind}, {"mode", mode}, {"target", target}, {"runs", runs}};
  std::unique_ptr<aq::Pipeline> pipeline;
  for (int r = 0; r < runs; ++r) {
    auto probe = std::make_shared<StageCpu>();
    // Fresh: nothing cached between runs.
    pipeline = std::make_unique<aq::Pipeline>(
        [probe](const std::string& stage, double f) { return (*probe)(stage, f); });
    const double c0 = cpuMs();
    probe->last = c0;
    const auto t0 = std::chrono::steady_clock::now();
    if (kind == "shape")
      pipeline->loadSoup(soup, name);
    else
      pipeline->loadFile(what);
    pipeline->remesh(options);
    wall.push_back(aq::elapsedMs(t0));
    cpu.push_back(cpuMs() - c0);
    for (const auto& [stage, ms] : pipeline->statistics().timings_ms) stages[stage].push_back(ms);
    probe->ms["param+tracing"] = probe->ms["parameterization"] + probe->ms["tracing"];
    for (const char* stage : kCpuStages) stage_cpu[stage].push_back(probe->ms[stage]);
    std::fprintf(stderr, "  %s %s run %d/%d: %.0f ms wall, %.0f ms CPU\n", name.c_str(),
                 mode.c_str(), r + 1, runs, wall.back(), cpu.back());
  }
  const aq::Statistics& s = pipeline->statistics();
  out["input"] = {{"vertices", s.input.vertices}, {"triangles", s.input.faces}};
  out["dense"] = {{"lines", s.dense.lines}, {"nodes", s.dense.nodes}};
  out["eliminated_lines"] = s.eliminated_lines;
  out["output"] = {{"vertices", s.output.vertices},
                   {"faces", s.output.faces},
                   {"quads", s.output.quads},
                   {"triangles", s.output.triangles},
                   {"other_polygons", s.output.other_polygons}};
  out["error"] = {{"hausdorff", s.error.hausdorff}, {"rms", s.error.rms}};
  json st;
  for (const char* stage : kStages) st[stage] = summary(stages[stage]);
  out["stages_ms"] = st;
  json sc;
  for (const char* stage : kCpuStages) sc[stage] = summary(stage_cpu[stage]);
  out["stages_cpu_ms"] = sc;
  out["wall_ms"] = summary(wall);  // measured here around load + remesh
  out["cpu_ms"] = summary(cpu);
  out["pipeline_peak_mb"] = s.peak_memory_mb;

  // Retargeting from the kept elimination sequence (anisotropic only: a
  // uniform "retarget" is a whole new remesh).
  json rt = json::array();
  if (options.mode == aq::RemeshMode::Anisotropic) {
    for (int t : {1000, 3000}) {
      std::vector<double> ms, metrics, cpu_rt, fast;
      int vertices = 0;
      for (int r = 0; r < retarget_runs; ++r) {
        pipeline->retarget(t == 1000 ? 3000 : 1000);  // start from the other target
        const double c0 = cpuMs();
        pipeline->retarget(t);
        cpu_rt.push_back(cpuMs() - c0);
        ms.push_back(pipeline->statistics().timings_ms.at("retarget"));
        metrics.push_back(pipeline->statistics().timings_ms.at("metrics"));
        vertices = pipeline->statistics().output.vertices;
        // The slider's path: extraction and mesh counts, metrics after release.
        pipeline->retarget(t == 1000 ? 3000 : 1000, false);
        pipeline->retarget(t, false);
        fast.push_back(pipeline->statistics().timings_ms.at("retarget"));
      }
      rt.push_back({{"target", t},
                    {"ms", summary(ms)},
                    {"metrics_ms", summary(metrics)},
                    {"cpu_ms", summary(cpu_rt)},
                    {"fast_ms", summary(fast)},
                    {"vertices", vertices}});
    }
  }
  out["retarget"] = rt;
  pipeline.reset();
  out["peak_memory_mb"] = aq::peakMemoryMb();  // VmHWM of this child: all of the above
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}
std::string ms3(const json& s) {  // "median (min–max)"
  return fmt("%.0f", s["median"].get<double>()) + " (" + fmt("%.0f", s["min"].get<double>()) + "–" +
         fmt("%.0f", s["max"].get<double>()) + ")";
}
std::string med(const json& s) {
  const double m = s["median"].get<double>();
  return m < 10 ? fmt("%.1f", m) : fmt("%.0f", m);
}

std::string markdown(const json& results) {
  std::ostringstream md;
  md << "### Per-stage wall time, median of the runs (ms)\n\n"
     << "| input | triangles | mode | runs | load | clean | curvature | cross field | "
        "parameterization | tracing | elimination | extraction | metrics | elim.+extr. |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& r : results) {
    const json& s = r["stages_ms"];
    md << "| " << r["name"].get<std::string>() << " | " << r["input"]["triangles"] << " | "
       << r["mode"].get<std::string>() << " | " << r["runs"];
    for (const char* st : {"load", "clean", "curvature", "cross_field", "parameterization",
                           "tracing", "elimination", "extraction", "metrics"})
      md << " | " << med(s[st]);
    md << " | "
       << fmt("%.0f",
              s["elimination"]["median"].get<double>() + s["extraction"]["median"].get<double>())
       << " |\n";
  }
  md << "\n### Per-stage CPU time (user + system), median of the runs (ms)\n\n"
     << "Measured between the pipeline's progress calls; parameterization and tracing "
        "interleave, so only their sum is shown.\n\n"
     << "| input | mode | load | clean | curvature | cross field | param.+tracing | elimination | "
        "extraction | metrics | sum |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& r : results) {
    const json& s = r["stages_cpu_ms"];
    md << "| " << r["name"].get<std::string>() << " | " << r["mode"].get<std::string>();
    double sum = 0;
    for (const char* st : kCpuStages) {
      md << " | " << med(s[st]);
      sum += s[st]["median"].get<double>();
    }
    md << " | " << fmt("%.0f", sum) << " |\n";
  }
  md << "\n### Totals, memory and output\n\n"
     << "| input | triangles | mode | total wall ms median (min–max) | CPU ms median (min–max) | "
        "peak memory MB (VmHWM) | MB per M triangles | dense lines | out vertices | out faces | "
        "quads % | RMS | Hausdorff |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& r : results) {
    const double tris = r["input"]["triangles"].get<double>();
    const double peak = r["peak_memory_mb"].get<double>();
    const json& o = r["output"];
    const double faces = o["faces"].get<double>();
    md << "| " << r["name"].get<std::string>() << " | " << r["input"]["triangles"] << " | "
       << r["mode"].get<std::string>() << " | " << ms3(r["wall_ms"]) << " | " << ms3(r["cpu_ms"])
       << " | " << fmt("%.0f", peak) << " | "
       << (tris >= 50000 ? fmt("%.0f", peak / tris * 1e6) : std::string("")) << " | "
       << r["dense"]["lines"] << " | " << o["vertices"] << " | " << o["faces"] << " | "
       << fmt("%.1f", faces > 0 ? 100.0 * o["quads"].get<double>() / faces : 0.0) << " | "
       << fmt("%.5f", r["error"]["rms"].get<double>()) << " | "
       << fmt("%.5f", r["error"]["hausdorff"].get<double>()) << " |\n";
  }
  md << "\n### Retargeting from the kept elimination sequence (anisotropic)\n\n"
     << "`retarget` = re-extraction + the metrics stage (shown apart); median (min–max) of 5 "
        "repeats. `fast` = `retarget(n, false)`, the slider's path (metrics after release).\n\n"
     << "| input | triangles | full run ms (median) | retarget(1000) ms median (min–max) | "
        "of which metrics | CPU ms | fast ms | vertices | retarget(3000) ms median (min–max) | "
        "of which metrics | CPU ms | fast ms | vertices |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& r : results) {
    if (r["retarget"].empty()) continue;
    md << "| " << r["name"].get<std::string>() << " | " << r["input"]["triangles"] << " | "
       << fmt("%.0f", r["wall_ms"]["median"].get<double>());
    for (const json& t : r["retarget"])
      md << " | " << fmt("%.1f", t["ms"]["median"].get<double>()) << " ("
         << fmt("%.1f", t["ms"]["min"].get<double>()) << "–"
         << fmt("%.1f", t["ms"]["max"].get<double>()) << ") | "
         << fmt("%.1f", t["metrics_ms"]["median"].get<double>()) << " | "
         << fmt("%.1f", t["cpu_ms"]["median"].get<double>()) << " | "
         << (t.contains("fast_ms") ? fmt("%.1f", t["fast_ms"]["median"].get<double>()) : "")
         << " | " << t["vertices"];
    md << " |\n";
  }
  return md.str();
}

}  // namespace

int main(int argc, char** argv) {
  aq::retainFreedMemory();
  int runs = 5, target = 2000;
  bool generated_inputs = true, huge = false, quick = false, uniform = true;
  std::string models_arg = "all", json_path, md_path, child, generated_list, from_json;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--runs")
      runs = std::max(1, std::stoi(next()));
    else if (a == "--target")
      target = std::stoi(next());
    else if (a == "--models")
      models_arg = next();
    else if (a == "--no-generated")
      generated_inputs = false;
    else if (a == "--huge")
      huge = true;
    else if (a == "--generated")
      generated_list = next();
    else if (a == "--quick")
      quick = true;
    else if (a == "--json")
      json_path = next();
    else if (a == "--md")
      md_path = next();
    else if (a == "--child")
      child = next();
    else if (a == "--from-json")
      from_json = next();
    else if (a == "--no-uniform")
      uniform = false;
    else {
      std::fprintf(
          stderr,
          "usage: bench_pipeline [--runs N] [--target N] [--models all|none|a,b] "
          "[--no-uniform] [--no-generated] [--generated torus-100k,ellipsoid-330k,torus-1m] "
          "[--huge] [--quick] "
          "[--json FILE] [--md FILE] [--from-json FILE]\n");
      return 2;
    }
  }
  if (!child.empty()) {
    try {
      return runChild(child, runs, target, 5);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", child.c_str(), e.what());
      return 3;
    }
  }

  if (!from_json.empty()) {  // only re-render the tables of an earlier --json
    std::ifstream in(from_json);
    if (!in) {
      std::fprintf(stderr, "bench_pipeline: cannot read %s\n", from_json.c_str());
      return 1;
    }
    const std::string md = markdown(json::parse(in)["inputs"]);
    std::fputs(md.c_str(), stdout);
    if (!md_path.empty()) std::ofstream(md_path) << md;
    return 0;
  }

  // The jobs: spec and number of runs.
  std::vector<std::pair<std::string, int>> jobs;
  std::vector<std::string> models;
  if (models_arg != "none" && fs::exists(AQ_SHARED_MODELS)) {
    std::vector<std::string> wanted;
    if (models_arg == "all" && quick)
      wanted = {"fandisk", "rocker-arm", "stanford-bunny"};
    else if (models_arg != "all") {
      std::stringstream list(models_arg);
      for (std::string m; std::getline(list, m, ',');) wanted.push_back(m);
    }
    for (const auto& e : fs::directory_iterator(AQ_SHARED_MODELS))
      if (e.path().extension() == ".obj" &&
          (wanted.empty() || std::count(wanted.begin(), wanted.end(), e.path().stem().string())))
        models.push_back(e.path().string());
    std::sort(models.begin(), models.end());
  } else if (models_arg != "none") {
    std::fprintf(stderr, "bench_pipeline: %s absent, skipping the real models\n", AQ_SHARED_MODELS);
  }
  for (const std::string& m : models) jobs.push_back({"model:anisotropic:" + m, runs});
  if (uniform)
    for (const std::string& m : models) jobs.push_back({"model:uniform:" + m, runs});
  if (!generated_list.empty()) {
    std::stringstream list(generated_list);
    for (std::string g; std::getline(list, g, ',');)
      jobs.push_back({"shape:anisotropic:" + g, g == "torus-100k" ? std::min(runs, 3) : 1});
  } else if (generated_inputs) {
    jobs.push_back({"shape:anisotropic:torus-100k", std::min(runs, 3)});
    if (!quick) jobs.push_back({"shape:anisotropic:ellipsoid-330k", 1});
    if (huge) jobs.push_back({"shape:anisotropic:torus-1m", 1});
  }

  json results = json::array();
  for (const auto& [spec, n] : jobs) {
    std::fprintf(stderr, "bench_pipeline: %s (%d runs)\n", spec.c_str(), n);
    const std::string cmd = "'/proc/" + std::to_string(getpid()) + "/exe' --child '" + spec +
                            "' --runs " + std::to_string(n) + " --target " + std::to_string(target);
    FILE* pipe = popen(cmd.c_str(), "r");
    if (!pipe) continue;
    std::string text;
    char buf[4096];
    for (size_t k; (k = std::fread(buf, 1, sizeof buf, pipe)) > 0;) text.append(buf, k);
    const int rc = pclose(pipe);
    if (rc != 0 || text.empty()) {
      std::fprintf(stderr, "bench_pipeline: %s failed (status %d)\n", spec.c_str(), rc);
      continue;
    }
    results.push_back(json::parse(text));
  }
  double load[3] = {0, 0, 0};
  getloadavg(load, 3);
  json all{{"target_vertices", target},
           {"runs", runs},
           {"nproc", sysconf(_SC_NPROCESSORS_ONLN)},
           {"loadavg_end", {load[0], load[1], load[2]}},
           {"inputs", results}};
  const std::string md = markdown(results);
  std::fputs(md.c_str(), stdout);
  if (!json_path.empty()) std::ofstream(json_path) << all.dump(2) << "\n";
  if (!md_path.empty()) std::ofstream(md_path) << md;
  return 0;
}
