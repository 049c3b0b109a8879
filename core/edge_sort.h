// Groups face sides by undirected edge in linear time: a counting sort on the
// smaller vertex, then a stable insertion sort of each (small) bucket on the
// larger one. Replaces a global comparison sort in every connectivity build.
#pragma once

#include <cstdint>
#include <vector>

namespace aq::detail {

inline uint64_t undirectedKey(int a, int b) {
  const uint64_t lo = static_cast<uint32_t>(a < b ? a : b), hi = static_cast<uint32_t>(a < b ? b : a);
  return lo << 32 | hi;
}

/// Reorders `items` by key(item) (an undirectedKey), keeping the input order among equal keys.
template <class Item, class KeyFn>
void sortByEdgeKey(std::vector<Item>& items, int num_vertices, KeyFn key) {
  std::vector<int> start(static_cast<size_t>(num_vertices) + 1, 0);
  for (const Item& it : items) ++start[(key(it) >> 32) + 1];
  for (int v = 0; v < num_vertices; ++v) start[v + 1] += start[v];
  std::vector<Item> sorted(items.size());
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (const Item& it : items) sorted[fill[key(it) >> 32]++] = it;
  for (int v = 0; v < num_vertices; ++v)
    for (int i = start[v] + 1; i < start[v + 1]; ++i) {
      Item x = sorted[i];
      const uint64_t k = key(x);
      int j = i - 1;
      while (j >= start[v] && key(sorted[j]) > k) {
        sorted[j + 1] = sorted[j];
        --j;
      }
      sorted[j + 1] = x;
    }
  items.swap(sorted);
}

}  // namespace aq::detail
