// STL reader, binary and ASCII, told apart by content (a binary file may begin
// with "solid" too): a file whose size is exactly 84 + 50·n for the count n in
// its header is binary; otherwise text beginning with "solid" is ASCII.
//
// STL stores every triangle with its own three corners. Corners with the same
// coordinates are welded here (exactly, bit for bit as float32), so the soup
// is indexed; clean() then welds what lies within its tolerance. ASCII values
// are rounded to float32 as binary STL stores them: the ASCII and the binary
// export of one part give the same mesh.
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "errors.h"
#include "io.h"
#include "io_text.h"

namespace aq {
namespace {

constexpr size_t kBinaryHeader = 84;    // 80-byte comment + uint32 triangle count
constexpr size_t kBinaryTriangle = 50;  // normal, 3 corners (12 float32), uint16 attribute

uint32_t readLe32(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

float readLeFloat(const uint8_t* p) {
  const uint32_t bits = readLe32(p);
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

// Welds corners with bit-identical float32 coordinates (−0 and +0 alike):
// open addressing over the unique corners, grown at half load, so its size
// follows the mesh, not the file's claims.
class ExactWelder {
 public:
  explicit ExactWelder(TriangleMesh* mesh) : mesh_(mesh), slots_(1024, -1) {}

  int add(float x, float y, float z) {
    const std::array<uint32_t, 3> key = {bitsOf(x), bitsOf(y), bitsOf(z)};
    size_t slot = hash(key) & (slots_.size() - 1);
    while (slots_[slot] >= 0) {
      if (keys_[slots_[slot]] == key) return slots_[slot];
      slot = (slot + 1) & (slots_.size() - 1);
    }
    const int index = static_cast<int>(keys_.size());
    slots_[slot] = index;
    keys_.push_back(key);
    mesh_->positions.emplace_back(x, y, z);
    if (2 * keys_.size() > slots_.size()) grow();
    return index;
  }

 private:
  static uint32_t bitsOf(float f) {
    if (f == 0.0f) f = 0.0f;  // −0 welds with +0
    uint32_t bits;
    std::memcpy(&bits, &f, 4);
    return bits;
  }
  static size_t hash(const std::array<uint32_t, 3>& k) {
    uint64_t h = k[0] * 0x9E3779B97F4A7C15ull;
    h = (h ^ k[1]) * 0xC2B2AE3D27D4EB4Full;
    h = (h ^ k[2]) * 0x165667B19E3779F9ull;
    return static_cast<size_t>(h ^ (h >> 29));
  }
  void grow() {
    std::vector<int> bigger(2 * slots_.size(), -1);
    for (size_t i = 0; i < keys_.size(); ++i) {
      size_t slot = hash(keys_[i]) & (bigger.size() - 1);
      while (bigger[slot] >= 0) slot = (slot + 1) & (bigger.size() - 1);
      bigger[slot] = static_cast<int>(i);
    }
    slots_.swap(bigger);
  }

  TriangleMesh* mesh_;
  std::vector<int> slots_;
  std::vector<std::array<uint32_t, 3>> keys_;
};

bool equalsIgnoreCase(const char* b, const char* e, const char* word) {
  const size_t n = std::strlen(word);
  if (static_cast<size_t>(e - b) != n) return false;
  for (size_t i = 0; i < n; ++i)
    if (std::tolower(static_cast<unsigned char>(b[i])) != word[i]) return false;
  return true;
}

// Text that begins with the keyword "solid" and holds no binary bytes in its
// first 4 KiB (a binary header beginning "solid" is followed by zeros or data).
bool looksLikeAsciiStl(const std::vector<uint8_t>& bytes) {
  size_t i = 0;
  if (bytes.size() >= 3 && bytes[0] == 0xEF && bytes[1] == 0xBB && bytes[2] == 0xBF) i = 3;
  while (i < bytes.size() && detail::isTextSpace(static_cast<char>(bytes[i]))) ++i;
  const char* p = reinterpret_cast<const char*>(bytes.data()) + i;
  const size_t left = bytes.size() - i;
  if (left < 5 || !equalsIgnoreCase(p, p + 5, "solid")) return false;
  if (left > 5 && !detail::isTextSpace(p[5])) return false;
  const size_t probe = std::min<size_t>(bytes.size(), 4096);
  for (size_t k = 0; k < probe; ++k) {
    const uint8_t c = bytes[k];
    if (c < 0x20 && !detail::isTextSpace(static_cast<char>(c))) return false;
  }
  return true;
}

void checkTriangleLimit(size_t triangles, const std::string& name, const LoadLimits& limits) {
  if (triangles > limits.max_triangles)
    throw ResourceLimitError(name + ": more than " + std::to_string(limits.max_triangles) +
                             " triangles (the limit)");
}

TriangleMesh readBinaryStl(const std::vector<uint8_t>& bytes, uint32_t count,
                           const std::string& name, const LoadLimits& limits) {
  checkTriangleLimit(count, name, limits);
  TriangleMesh mesh;
  mesh.triangles.reserve(count);  // bounded: the size check and the limit passed
  ExactWelder welder(&mesh);
  const uint8_t* p = bytes.data() + kBinaryHeader;
  for (uint32_t t = 0; t < count; ++t, p += kBinaryTriangle) {
    std::array<int, 3> corners;
    for (int c = 0; c < 3; ++c) {
      const uint8_t* v = p + 12 + 12 * c;  // after the normal
      const float x = readLeFloat(v), y = readLeFloat(v + 4), z = readLeFloat(v + 8);
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
        throw InvalidInputError(name + ": triangle " + std::to_string(t + 1) +
                                " has a coordinate that is not finite");
      corners[c] = welder.add(x, y, z);
    }
    mesh.triangles.push_back(corners);
  }
  return mesh;
}

TriangleMesh readAsciiStl(const std::vector<uint8_t>& bytes, const std::string& name,
                          LoadInfo* info, const LoadLimits& limits) {
  const char* begin = reinterpret_cast<const char*>(bytes.data());
  detail::TextTokens tokens(begin, begin + bytes.size());
  if (bytes.size() >= 3 && bytes[0] == 0xEF && bytes[1] == 0xBB && bytes[2] == 0xBF)
    tokens = detail::TextTokens(begin + 3, begin + bytes.size());
  TriangleMesh mesh;
  ExactWelder welder(&mesh);
  std::vector<int> corners;
  const char *b = nullptr, *e = nullptr;
  auto at = [&](int line) { return name + ":" + std::to_string(line) + ": "; };
  auto fail = [&](const std::string& what) -> InvalidInputError {
    return InvalidInputError(at(tokens.line()) + what);
  };
  auto token = [&](const char* context) {
    if (!tokens.next(&b, &e))
      throw InvalidInputError(name + ": truncated ASCII STL (the file ends " + context + ")");
  };
  auto expect = [&](const char* word, const char* context) {
    token(context);
    if (!equalsIgnoreCase(b, e, word))
      throw fail(std::string("expected '") + word + "', got '" + std::string(b, e).substr(0, 40) +
                 "'");
  };
  auto number = [&](const char* context) {
    token(context);
    double v = 0;
    if (!detail::parseNumber(b, e, &v))
      throw fail("malformed number '" + std::string(b, e).substr(0, 40) + "' " + context);
    return v;
  };
  // The rest of a "solid" / "endsolid" line is a free-form name; a keyword
  // there (a file written on one line) ends it.
  auto skipName = [&](const char* stop_word) {
    const int line = tokens.line();
    for (;;) {
      const auto state = tokens.save();
      if (!tokens.next(&b, &e)) return;
      if (tokens.line() != line || equalsIgnoreCase(b, e, stop_word)) {
        tokens.restore(state);
        return;
      }
    }
  };
  int solids = 0;
  while (!tokens.atEnd()) {
    expect("solid", "before 'solid'");
    const int solid_line = tokens.line();
    ++solids;
    skipName("facet");
    const std::string inside = "inside the solid begun on line " + std::to_string(solid_line);
    for (;;) {
      token(inside.c_str());
      if (equalsIgnoreCase(b, e, "endsolid")) {
        skipName("solid");
        break;
      }
      if (!equalsIgnoreCase(b, e, "facet"))
        throw fail("expected 'facet' or 'endsolid', got '" + std::string(b, e).substr(0, 40) + "'");
      const char* in_facet = "inside a facet";
      expect("normal", in_facet);
      for (int k = 0; k < 3; ++k) number("in a facet normal");
      expect("outer", in_facet);
      expect("loop", in_facet);
      corners.clear();
      for (;;) {
        token(in_facet);
        if (equalsIgnoreCase(b, e, "endloop")) break;
        if (!equalsIgnoreCase(b, e, "vertex"))
          throw fail("expected 'vertex' or 'endloop', got '" + std::string(b, e).substr(0, 40) +
                     "'");
        float xyz[3];
        for (float& c : xyz) {
          const double v = number("in a vertex");
          c = static_cast<float>(v);
          if (!std::isfinite(v)) throw fail("vertex coordinate is not finite");
          if (!std::isfinite(c)) throw fail("vertex coordinate outside the range of a float");
        }
        corners.push_back(welder.add(xyz[0], xyz[1], xyz[2]));
        if (corners.size() > 1024) throw fail("facet with more than 1024 vertices");
      }
      if (corners.size() < 3) throw fail("facet with fewer than 3 vertices");
      expect("endfacet", in_facet);
      if (corners.size() > 3 && info) ++info->polygons_triangulated;
      for (size_t i = 1; i + 1 < corners.size(); ++i)
        mesh.triangles.push_back({corners[0], corners[i], corners[i + 1]});
      checkTriangleLimit(mesh.triangles.size(), name, limits);
    }
  }
  if (solids == 0) throw InvalidInputError(name + ": empty ASCII STL (no 'solid')");
  return mesh;
}

}  // namespace

bool looksLikeStl(const std::vector<uint8_t>& bytes) {
  if (bytes.size() >= kBinaryHeader &&
      bytes.size() == kBinaryHeader + kBinaryTriangle * uint64_t{readLe32(bytes.data() + 80)})
    return true;
  return looksLikeAsciiStl(bytes);
}

TriangleMesh readStl(const std::vector<uint8_t>& bytes, const std::string& name, LoadInfo* info,
                     const LoadLimits& limits) {
  if (bytes.empty()) throw InvalidInputError(name + ": empty file");
  if (bytes.size() > limits.max_bytes)
    throw ResourceLimitError(name + ": file is larger than the limit of " +
                             std::to_string(limits.max_bytes >> 20) + " MiB");
  LoadInfo local_info;
  TriangleMesh mesh;
  const uint64_t count = bytes.size() >= kBinaryHeader ? readLe32(bytes.data() + 80) : 0;
  const uint64_t expected = kBinaryHeader + kBinaryTriangle * count;
  if (bytes.size() >= kBinaryHeader && bytes.size() == expected) {
    mesh = readBinaryStl(bytes, static_cast<uint32_t>(count), name, limits);
  } else if (looksLikeAsciiStl(bytes)) {
    mesh = readAsciiStl(bytes, name, &local_info, limits);
  } else if (bytes.size() < kBinaryHeader) {
    throw InvalidInputError(name + ": not an STL file (no ASCII 'solid' and shorter than the " +
                            std::to_string(kBinaryHeader) + "-byte binary header)");
  } else if (bytes.size() < expected) {
    throw InvalidInputError(name + ": truncated binary STL: its header announces " +
                            std::to_string(count) + " triangles (" + std::to_string(expected) +
                            " bytes), the file has " + std::to_string(bytes.size()) + " bytes");
  } else {
    // Bytes past the announced triangles (padding some exporters write) are ignored.
    mesh = readBinaryStl(bytes, static_cast<uint32_t>(count), name, limits);
  }
  if (mesh.triangles.empty()) throw InvalidInputError(name + ": no triangles in the STL file");
  if (info) *info = local_info;
  return mesh;
}

}  // namespace aq
