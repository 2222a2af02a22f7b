// Exports of a session that the CLI offers: MCAP (core/record/mcap_export.h) and, when this build
// has VTK, the trajectories as VTK XML PolyData (app/export/vtp_export.h).
#pragma once

#include "core/record/mcap_export.h"
#include "core/record/session_reader.h"

namespace qs::cli {
// "" on success, else one line saying what went wrong (no VTK in this build, an unwritable file).
std::string ExportVtp(const SessionReader& session, const std::string& path);
}  // namespace qs::cli

namespace qs {
using cli::ExportVtp;
}
