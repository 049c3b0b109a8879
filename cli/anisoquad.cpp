// anisoquad: the command-line remesher (DESIGN.md §2 "Command-line tool").
// Exit codes: 0 success, 1 bad input, 2 bad usage, 3 internal failure.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>

#include "errors.h"
#include "io.h"
#include "memory.h"
#include "pipeline.h"

namespace {

const char* kUsage =
    "usage: anisoquad INPUT [-o OUTPUT] [--target-vertices N] [--spacing S]\n"
    "                 [--mode anisotropic|uniform] [--alpha-n A] [--alpha-v B] [--quads-only]\n"
    "                 [--crease-angle DEG|off] [--creases CREASES.obj]\n"
    "                 [--stats STATS.json] [--lines LINES.obj] [--field FIELD.obj] [--quiet]\n"
    "\n"
    "  INPUT               .obj, .gltf, .glb, .stl (binary or ASCII) or .ply (ASCII or binary)\n"
    "  -o OUTPUT           .obj (polygons) or .gltf/.glb (triangulated + edge lines)\n"
    "  --target-vertices N output vertex count (default 2000)\n"
    "  --spacing S         dense line spacing, fraction of the bounding-box diagonal (default: "
    "auto)\n"
    "  --mode M            anisotropic (default) or uniform (no elimination)\n"
    "  --alpha-n A         weight of the normal-variation term (default 0.5)\n"
    "  --alpha-v B         weight of the volume term (default 0.5)\n"
    "  --quads-only        pure quads (100 %): odd faces joined by edge midpoints, then cut\n"
    "                      into quads; the target counts the final mesh\n"
    "  --crease-angle DEG  edges sharper than DEG degrees are creases: lines run along them,\n"
    "                      are never removed, and their corners are vertices (default off;\n"
    "                      35 is a good start for CAD parts)\n"
    "  --creases FILE      write the detected crease curves as OBJ polylines\n"
    "  --stats FILE        write statistics as JSON\n"
    "  --lines FILE        write the dense curvature lines as OBJ polylines\n"
    "  --field FILE        write the cross field as OBJ line segments\n"
    "  --max-triangles N   refuse inputs with more triangles (default 50000000)\n"
    "  --max-memory MB     refuse inputs whose run is estimated to need more memory (default "
    "8192)\n"
    "  --quiet             no progress on stderr\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Arguments {
  std::string input, output, stats, lines, field, creases;
  aq::RemeshOptions options;
  bool quiet = false;
};

double parseNumber(const std::string& flag, const char* text) {
  char* end = nullptr;
  const double value = std::strtod(text, &end);
  if (end == text || *end != '\0' || !std::isfinite(value))
    throw UsageError(flag + " expects a number, got '" + text + "'");
  return value;
}

Arguments parseArguments(int argc, char** argv) {
  Arguments args;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) throw UsageError(a + " expects a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "-o" || a == "--output") {
      args.output = value();
    } else if (a == "--target-vertices") {
      const double n = parseNumber(a, value());
      if (n < 4 || n > 1e8 || n != std::floor(n))
        throw UsageError("--target-vertices expects an integer from 4 to 100000000");
      args.options.target_vertices = static_cast<int>(n);
    } else if (a == "--spacing") {
      args.options.spacing = parseNumber(a, value());
      if (!(args.options.spacing > 0 && args.options.spacing < 1))
        throw UsageError("--spacing expects a fraction of the diagonal in (0, 1)");
    } else if (a == "--mode") {
      const std::string m = value();
      if (m == "anisotropic")
        args.options.mode = aq::RemeshMode::Anisotropic;
      else if (m == "uniform")
        args.options.mode = aq::RemeshMode::Uniform;
      else
        throw UsageError("--mode expects anisotropic or uniform, got '" + m + "'");
    } else if (a == "--alpha-n") {
      args.options.alpha_n = parseNumber(a, value());
      if (args.options.alpha_n < 0) throw UsageError("--alpha-n must be >= 0");
    } else if (a == "--alpha-v") {
      args.options.alpha_v = parseNumber(a, value());
      if (args.options.alpha_v < 0) throw UsageError("--alpha-v must be >= 0");
    } else if (a == "--crease-angle") {
      const std::string v = value();
      if (v == "off") {
        args.options.creases.angle = 0;
      } else {
        const double deg = parseNumber(a, v.c_str());
        if (!(deg > 0 && deg < 180))
          throw UsageError("--crease-angle expects degrees in (0, 180) or off, got '" + v + "'");
        args.options.creases.angle = deg * 3.14159265358979323846 / 180.0;
      }
    } else if (a == "--creases") {
      args.creases = value();
    } else if (a == "--quads-only") {
      args.options.quads_only = true;
    } else if (a == "--stats") {
      args.stats = value();
    } else if (a == "--lines") {
      args.lines = value();
    } else if (a == "--field") {
      args.field = value();
    } else if (a == "--max-triangles") {
      const double n = parseNumber(a, value());
      if (n < 1) throw UsageError("--max-triangles must be positive");
      args.options.limits.max_triangles = static_cast<size_t>(n);
    } else if (a == "--max-memory") {
      const double mb = parseNumber(a, value());
      if (mb < 1 || mb > 1e9)
        throw UsageError("--max-memory expects megabytes from 1 to 1000000000");
      args.options.limits.max_memory_mb = static_cast<size_t>(mb);
    } else if (a == "--quiet" || a == "-q") {
      args.quiet = true;
    } else if (!a.empty() && a[0] == '-') {
      throw UsageError("unknown option '" + a + "'");
    } else if (args.input.empty()) {
      args.input = a;
    } else {
      throw UsageError("more than one input file ('" + args.input + "' and '" + a + "')");
    }
  }
  if (args.input.empty()) throw UsageError("no input file");
  for (const std::string* out : {&args.output}) {
    const aq::MeshFormat format = aq::formatFromName(*out);
    if (!out->empty() && format != aq::MeshFormat::Obj && format != aq::MeshFormat::Gltf &&
        format != aq::MeshFormat::Glb)
      throw UsageError("output '" + *out + "' must end in .obj, .gltf or .glb");
  }
  return args;
}

// One line per stage on stderr, redrawn in place while the stage runs on a terminal.
class ProgressPrinter {
 public:
  explicit ProgressPrinter(bool quiet) : quiet_(quiet), tty_(isatty(fileno(stderr))) {}
  bool operator()(const std::string& stage, double fraction) {
    if (quiet_) return true;
    if (stage != stage_) {
      if (!stage_.empty() && tty_) std::fputc('\n', stderr);
      stage_ = stage;
      last_ = -1;
    }
    const int percent = static_cast<int>(fraction * 100.0 + 0.5);
    if (tty_) {
      if (percent == last_) return true;
      const int width = 30, filled = percent * width / 100;
      std::fprintf(stderr, "\r%-18s [%.*s%*s] %3d%%", stage.c_str(), filled,
                   "##############################", width - filled, "", percent);
    } else if (percent == 100 || last_ < 0) {
      std::fprintf(stderr, "%-18s %3d%%\n", stage.c_str(), percent);
    }
    last_ = percent;
    std::fflush(stderr);
    return true;
  }
  void finish() {
    if (!quiet_ && tty_ && !stage_.empty()) std::fputc('\n', stderr);
  }

 private:
  bool quiet_, tty_;
  std::string stage_;
  int last_ = -1;
};

}  // namespace

int main(int argc, char** argv) {
  aq::retainFreedMemory();
  Arguments args;
  try {
    args = parseArguments(argc, argv);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "anisoquad: %s\n%s", e.what(), kUsage);
    return 2;
  }
  ProgressPrinter printer(args.quiet);
  try {
    for (const std::string* out :
         {&args.output, &args.lines, &args.field, &args.creases, &args.stats})
      if (!out->empty()) aq::checkWritable(*out);
    aq::Pipeline pipeline([&printer](const std::string& s, double f) { return printer(s, f); });
    pipeline.loadFile(args.input, args.options.limits, args.options.clean);
    pipeline.remesh(args.options);
    // Serialize everything first so that a failure leaves no partial output.
    std::vector<std::pair<std::string, std::vector<uint8_t>>> outputs;
    if (!args.output.empty())
      outputs.push_back(
          {args.output, aq::writeMesh(pipeline.result(), aq::formatFromName(args.output))});
    if (!args.lines.empty())
      outputs.push_back({args.lines, aq::writeObjPolylines(pipeline.linePolylines())});
    if (!args.field.empty())
      outputs.push_back({args.field, aq::writeObjPolylines(pipeline.fieldPolylines())});
    if (!args.creases.empty())
      outputs.push_back({args.creases, aq::writeObjPolylines(pipeline.creasePolylines())});
    const std::string json = pipeline.statistics().toJson();
    if (!args.stats.empty())
      outputs.push_back({args.stats, std::vector<uint8_t>(json.begin(), json.end())});
    for (const auto& [path, bytes] : outputs) aq::writeFileAtomic(path, bytes);
    printer.finish();
    if (args.stats.empty() && !args.quiet) std::printf("%s\n", json.c_str());
    const auto& out = pipeline.statistics().output;
    if (!args.quiet)
      std::fprintf(stderr, "anisoquad: %d vertices, %d faces (%d quads)%s%s\n", out.vertices,
                   out.faces, out.quads, out.note.empty() ? "" : "; ", out.note.c_str());
    return 0;
  } catch (const aq::InvalidInputError& e) {
    printer.finish();
    std::fprintf(stderr, "anisoquad: %s\n", e.what());
    return 1;
  } catch (const aq::ResourceLimitError& e) {
    printer.finish();
    std::fprintf(stderr, "anisoquad: %s\n", e.what());
    return 1;
  } catch (const aq::IOError& e) {
    printer.finish();
    std::fprintf(stderr, "anisoquad: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    printer.finish();
    std::fprintf(stderr, "anisoquad: %s: out of memory\n", args.input.c_str());
    return 3;
  } catch (const std::exception& e) {
    printer.finish();
    std::fprintf(stderr, "anisoquad: internal error on %s: %s\n", args.input.c_str(), e.what());
    return 3;
  }
}
