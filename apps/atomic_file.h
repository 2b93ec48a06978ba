// AtomicFile lives in the mesh library (opd/atomic_file.h); the apps name it opd::app::AtomicFile.
#pragma once

#include "opd/atomic_file.h"

namespace opd::app {
using opd::AtomicFile;
}  // namespace opd::app
