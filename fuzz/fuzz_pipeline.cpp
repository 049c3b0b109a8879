// libFuzzer target: the whole pipeline (clean, curvature, cross field, PGP,
// tracing, elimination, extraction, metrics, retarget) on small fuzzed meshes
// (byte layout in fuzz_mesh_bytes.h). Every input must either give a result
// or raise an aq::Error; anything else (a crash, a sanitizer report, a hang)
// is a bug. With AQ_FUZZ_STRICT=1 in the environment, a result that is not a
// valid mesh with the repaired input's topology also aborts.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "errors.h"
#include "fuzz_mesh_bytes.h"
#include "pipeline.h"
#include "topology.h"

namespace {

bool strict() {
  static const bool on = [] {
    const char* s = std::getenv("AQ_FUZZ_STRICT");
    return s && s[0] == '1';
  }();
  return on;
}

void checkResult(const aq::Pipeline& p) {
  if (!strict()) return;
  const aq::PolygonMeshCheck c = aq::checkPolygonMesh(p.result());
  const auto& in = p.statistics().input;
  if (!c.valid() || c.faces == 0 || c.euler_characteristic != in.euler_characteristic ||
      c.components != in.components)
    __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  aq::fuzz::FuzzCase fc;
  if (!aq::fuzz::decodeMeshBytes(data, size, &fc)) return 0;
  try {
    // A few hundred metric samples: under the sanitizers 20000 per side took
    // most of each run (about 9 runs in 20 s).
    fc.options.quality.distance.samples_per_side = 256;
    aq::Pipeline pipeline;
    pipeline.loadSoup(fc.soup, "fuzz");
    pipeline.remesh(fc.options);
    checkResult(pipeline);
    pipeline.retarget(fc.options.target_vertices * 2);
    checkResult(pipeline);
  } catch (const aq::Error&) {
  }
  return 0;
}
