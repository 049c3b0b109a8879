// libFuzzer target: the whole pipeline (clean, curvature, cross field, PGP,
// tracing, elimination, extraction, metrics, retarget) on small fuzzed meshes.
// Every input must either give a result or raise an aq::Error; anything else
// (a crash, a sanitizer report, a hang) is a bug.
//
// Byte layout (everything past the end reads as zero):
//   [0]  flags: bit 0 uniform mode, bit 1 float32 coordinates (else lattice),
//        bits 2-7 target vertices (4 + value)
//   [1]  vertex count - 3 (mod 40)
//   then per vertex 3 coordinates: a signed byte on a lattice (coincident,
//        collinear and coplanar points are frequent) or 4 raw float32 bytes
//        (NaN, inf, huge and tiny magnitudes)
//   then triangles: 3 vertex bytes each (mod vertex count), at most 64.
// With AQ_FUZZ_STRICT=1 in the environment, a result that is not a valid mesh
// with the repaired input's topology also aborts.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "errors.h"
#include "pipeline.h"
#include "topology.h"

namespace {

class Bytes {
 public:
  Bytes(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  uint8_t byte() { return pos_ < size_ ? data_[pos_++] : 0; }
  float float32() {
    uint8_t b[4] = {byte(), byte(), byte(), byte()};
    float f;
    std::memcpy(&f, b, 4);
    return f;
  }
  bool done() const { return pos_ >= size_; }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
};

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
  if (size < 2) return 0;
  Bytes in(data, size);
  const uint8_t flags = in.byte();
  const bool uniform = flags & 1;
  const bool floats = flags & 2;
  const int target = 4 + (flags >> 2);
  const int nv = 3 + in.byte() % 40;
  aq::TriangleMesh soup;
  for (int i = 0; i < nv; ++i) {
    double xyz[3];
    for (double& c : xyz) c = floats ? in.float32() : static_cast<int8_t>(in.byte()) / 16.0;
    soup.positions.emplace_back(xyz[0], xyz[1], xyz[2]);
  }
  while (!in.done() && soup.triangles.size() < 64) {
    const int a = in.byte() % nv, b = in.byte() % nv, c = in.byte() % nv;
    soup.triangles.push_back({a, b, c});
  }
  if (soup.triangles.empty()) return 0;
  aq::RemeshOptions options;
  options.target_vertices = target;
  options.mode = uniform ? aq::RemeshMode::Uniform : aq::RemeshMode::Anisotropic;
  try {
    aq::Pipeline pipeline;
    pipeline.loadSoup(soup, "fuzz");
    pipeline.remesh(options);
    checkResult(pipeline);
    pipeline.retarget(target * 2);
    checkResult(pipeline);
  } catch (const aq::Error&) {
  }
  return 0;
}
