#include "core/record/mcap_export.h"
namespace qs { McapExportStats ExportMcap(const SessionReader&, const std::string& path) { throw SessionError(path + ": MCAP export not built yet"); } }
