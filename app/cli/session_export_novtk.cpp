// ExportVtp in a build without VTK (QS_BUILD_UI=OFF).
#include "app/cli/session_export.h"

namespace qs::cli {
std::string ExportVtp(const SessionReader&, const std::string& path) {
  return path + ": this build has no VTK (configured with QS_BUILD_UI=OFF); --csv has the same trajectories";
}
}  // namespace qs::cli
