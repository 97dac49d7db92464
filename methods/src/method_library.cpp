// The methods library: every method lives in its own translation unit and registers itself with
// the core's MethodRegistry; this unit only anchors the library so that it is never empty.
#include "regbench/core/registry.hpp"

namespace regbench {
int methods_library_anchor() { return 0; }
}  // namespace regbench
