// libFuzzer target: the OBJ reader followed by the repair stage. Any input
// must either load or raise an aq::Error; anything else is a bug.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "clean.h"
#include "errors.h"
#include "io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<uint8_t> bytes(data, data + size);
  aq::LoadLimits limits;
  limits.max_triangles = 200000;
  try {
    aq::LoadInfo info;  // with the sharp edges the file marks (markedEdges)
    const aq::TriangleMesh soup = aq::readObj(bytes, "fuzz.obj", &info, limits);
    aq::clean(soup);
  } catch (const aq::Error&) {
  }
  return 0;
}
