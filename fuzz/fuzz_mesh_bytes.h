// Decodes fuzz bytes into a small triangle soup plus remesh options; shared by
// fuzz_pipeline.cpp and the replay of fuzz/regressions/pipeline-* in
// tests/test_hostile.cpp.
//
// Byte layout (everything past the end reads as zero):
//   [0]  flags: bit 0 uniform mode, bit 1 float32 coordinates (else lattice),
//        bits 2-7 target vertices (4 + value)
//   [1]  bits 0-5: vertex count - 3 (mod 40); bits 6-7: dense line spacing
//        0.3, 0.15, 0.1 or 0.06 of the diagonal (explicit: the automatic
//        spacing always builds >= 8192 dense vertices, seconds per input
//        under the sanitizers)
//   then per vertex 3 coordinates: a signed byte on a lattice (coincident,
//        collinear and coplanar points are frequent; 16 = 1.0) or 4 raw
//        float32 bytes (NaN, inf, huge and tiny magnitudes)
//   then triangles: 3 vertex bytes each (mod vertex count), at most 64.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "mesh.h"
#include "pipeline.h"

namespace aq::fuzz {

struct FuzzCase {
  TriangleMesh soup;
  RemeshOptions options;
};

/// False when the bytes hold no triangle.
inline bool decodeMeshBytes(const uint8_t* data, size_t size, FuzzCase* out) {
  size_t pos = 0;
  auto byte = [&]() -> uint8_t { return pos < size ? data[pos++] : 0; };
  if (size < 2) return false;
  const uint8_t flags = byte();
  const bool floats = flags & 2;
  out->options = RemeshOptions();
  out->options.mode = (flags & 1) ? RemeshMode::Uniform : RemeshMode::Anisotropic;
  out->options.target_vertices = 4 + (flags >> 2);
  const uint8_t counts = byte();
  const int nv = 3 + (counts & 63) % 40;
  static constexpr double kSpacing[4] = {0.3, 0.15, 0.1, 0.06};
  out->options.spacing = kSpacing[counts >> 6];
  out->soup = TriangleMesh();
  for (int i = 0; i < nv; ++i) {
    double xyz[3];
    for (double& c : xyz) {
      if (floats) {
        const uint8_t b[4] = {byte(), byte(), byte(), byte()};
        float f;
        std::memcpy(&f, b, 4);
        c = f;
      } else {
        c = static_cast<int8_t>(byte()) / 16.0;
      }
    }
    out->soup.positions.emplace_back(xyz[0], xyz[1], xyz[2]);
  }
  while (pos < size && out->soup.triangles.size() < 64) {
    const int a = byte() % nv, b = byte() % nv, c = byte() % nv;
    out->soup.triangles.push_back({a, b, c});
  }
  return !out->soup.triangles.empty();
}

}  // namespace aq::fuzz
