// test_point: named moments of a run where a kill test may pause the process (to kill it
// there) and learn where it was. Inactive, and one branch, unless the environment asks:
//   JAMLINES_TEST_PAUSE=<prefix>:<microseconds>  pause at every point whose name starts with prefix
//   JAMLINES_TEST_POINT_FILE=<path>              "in <name>" / "after <name>" written there
// Not part of any user interface (no option, no help text).
#pragma once

namespace jamlines {

void test_point(const char* name);

}  // namespace jamlines
