#include "curvature.h"

#include <gtest/gtest.h>
