#include "acoustics/propagation.h"

namespace upsim::acoustics {}  // namespace upsim::acoustics
