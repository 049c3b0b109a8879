// libFuzzer target: the glTF (JSON) and GLB readers followed by the repair
// stage. The first byte picks the container, the rest is the file.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "clean.h"
#include "errors.h"
#include "io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const bool binary = data[0] & 1;
  const std::vector<uint8_t> bytes(data + 1, data + size);
  aq::LoadLimits limits;
  limits.max_triangles = 200000;
  try {
    aq::LoadInfo info;  // with the sharp edges the normals mark (markedEdges)
    const aq::TriangleMesh soup = aq::readGltf(bytes, binary, binary ? "fuzz.glb" : "fuzz.gltf", {}, &info, limits);
    aq::clean(soup);
  } catch (const aq::Error&) {
  }
  return 0;
}
