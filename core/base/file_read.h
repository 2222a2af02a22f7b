// Bounded reads of input files: only a regular file (not a directory, FIFO, device such as
// /dev/zero, or socket) of at most max_bytes is read, so no input can hang a command or grow
// its memory without bound. Every reader of a user-supplied file goes through here.
#pragma once

#include <cstddef>
#include <string>

#include "core/base/input_error.h"

namespace qs {

// Input limits. 64 MiB is far beyond any config, calibration or list we read and bounds a
// mistaken or hostile file; images and PFM maps have their own budgets (io/image_file.h).
constexpr std::size_t kMaxTextFileBytes = std::size_t{64} << 20;

// Throws InputError "<what> <path>: <reason>" when path is missing, not a regular file,
// unreadable or larger than max_bytes; `what` names the role ("config", "calibration", ...).
// The check is on the opened descriptor (fstat), so a path swapped after the check is caught too.
std::string ReadInputFile(const std::string& path, std::size_t max_bytes, const std::string& what);

// The same checks without reading: throws as ReadInputFile would, returns the size in bytes.
std::size_t CheckInputFile(const std::string& path, std::size_t max_bytes, const std::string& what);

}  // namespace qs
