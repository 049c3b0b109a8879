// How the process keeps the memory it frees. The pipeline allocates and frees
// buffers of a few to a few tens of megabytes in every stage (per-vertex and
// per-face arrays of a working mesh of 50 000-180 000 triangles). glibc serves
// blocks above its mmap threshold (128 KB, rising to at most 32 MB) straight
// from the kernel and returns them on free, so each stage faults its pages in
// again: 12 % of a run's samples were page faults (perf, the extruder cover
// at 2000, uniform).
#pragma once

namespace aq {

/// Keeps blocks up to 32 MB on the heap and trims its top only past 256 MB
/// (glibc's mallopt; elsewhere, and under sanitizers, nothing changes).
/// Measured over the 126 runs of the real meshes: 20 % less time, 10-45 %
/// more peak memory (the boot at 4000: 124 → 158 MB). For programs, not the
/// library: call it once at the start of main.
void retainFreedMemory();

}  // namespace aq
