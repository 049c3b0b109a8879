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

}  // namespace aq
