// Fork-join over an index range: two threads natively (the pipeline's stages
// are chains of sequential solves, so a second core is mostly idle), a plain
// loop under Emscripten (the wasm build has no threads). Only for loops whose
// iterations are independent and write disjoint outputs: the results are
// then the serial loop's, bit for bit.
#pragma once

#ifndef __EMSCRIPTEN__
#include <future>
#endif

namespace aq {

template <typename Body>
void parallelFor(int begin, int end, Body&& body, int min_parallel = 16384) {
#ifndef __EMSCRIPTEN__
  if (end - begin >= min_parallel) {
    const int mid = begin + (end - begin) / 2;
    // The future's destructor joins if the first half throws.
    auto second = std::async(std::launch::async, [&] {
      for (int i = mid; i < end; ++i) body(i);
    });
    for (int i = begin; i < mid; ++i) body(i);
    second.get();
    return;
  }
#endif
  for (int i = begin; i < end; ++i) body(i);
}

/// For loops that append to their output: body(begin, end, half) runs on
/// [0, mid) with half 0 and [mid, n) with half 1, natively concurrently when n
/// is large; the caller joins half 1's output after half 0's. Returns mid (n
/// when the range was not split: half 1 then never runs).
template <typename Body>
int inTwoHalves(int n, Body&& body, int min_parallel = 16384) {
#ifndef __EMSCRIPTEN__
  if (n >= min_parallel) {
    const int mid = n / 2;
    auto second = std::async(std::launch::async, [&] { body(mid, n, 1); });
    body(0, mid, 0);
    second.get();
    return mid;
  }
#endif
  body(0, n, 0);
  return n;
}

}  // namespace aq
