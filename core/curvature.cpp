#include "curvature.h"
