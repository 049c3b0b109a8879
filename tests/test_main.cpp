// GoogleTest's main, after the allocator setting every program of the
// project makes (memory.h), so that the pipeline runs here as in the CLI.
#include <gtest/gtest.h>

#include "memory.h"

int main(int argc, char** argv) {
  aq::retainFreedMemory();
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
