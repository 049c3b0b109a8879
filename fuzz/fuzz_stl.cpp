// libFuzzer target: the STL reader (binary and ASCII, told apart by content)
// followed by the repair stage. Any input must either load or raise an
// aq::Error; anything else is a bug. Seeds: fuzz/seeds/stl and the
// assimp-testmodels STL files (scripts/fuzz.sh).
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
    const aq::TriangleMesh soup = aq::readStl(bytes, "fuzz.stl", nullptr, limits);
    aq::clean(soup);
  } catch (const aq::Error&) {
  }
  return 0;
}
