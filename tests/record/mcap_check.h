// RunMcapCheck: reads an MCAP file with Foxglove's own reader, @mcap/core under Node
// (tests/interop/mcap_check/check.mjs), and returns what it printed as JSON:
//   {"profile", "library", "channels": [{"id", "topic", "messageEncoding", "schemaName",
//    "schemaEncoding", "count"}], "messageCount", "timeOrdered", "startTime", "endTime",
//    "jsonValid", "chunkCount", "errors": [...], "exitCode"}
// Needs the compile definitions QS_NODE_EXECUTABLE and QS_MCAP_CHECK_DIR (tests/CMakeLists.txt).
// When node or the npm packages are missing, or the script's output is not JSON, it records a
// GoogleTest failure that says what to do and returns {"errors": [that message]}, so a caller's
// check of "errors" fails too. Header-only; include it from any test.
#pragma once

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#ifndef QS_NODE_EXECUTABLE
#error "QS_NODE_EXECUTABLE must be defined (find_program(NODE node) in tests/CMakeLists.txt)"
#endif
#ifndef QS_MCAP_CHECK_DIR
#error "QS_MCAP_CHECK_DIR must be defined (tests/CMakeLists.txt)"
#endif

namespace qs::mcap_test {

inline std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

inline nlohmann::json RunMcapCheck(const std::string& mcap_path) {
  namespace fs = std::filesystem;
  auto failure = [](const std::string& message) {
    ADD_FAILURE() << message;
    return nlohmann::json{{"errors", nlohmann::json::array({message})}};
  };
  const std::string node = QS_NODE_EXECUTABLE;
  const fs::path dir = QS_MCAP_CHECK_DIR;
  if (node.empty() || node.find("NOTFOUND") != std::string::npos || !fs::exists(node)) {
    return failure("node was not found when CMake configured (QS_NODE_EXECUTABLE='" + node +
                   "'): run scripts/install-deps.sh, then configure again");
  }
  if (!fs::exists(dir / "node_modules" / "@mcap" / "core" / "package.json")) {
    return failure("the npm packages of " + dir.string() +
                   " are not installed: run scripts/install-deps.sh");
  }
  const std::string command = ShellQuote(node) + " " + ShellQuote((dir / "check.mjs").string()) +
                              " " + ShellQuote(mcap_path);
  std::FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return failure("cannot run: " + command);
  std::string output;
  std::array<char, 4096> buffer{};
  for (std::size_t n; (n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0;)
    output.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  const int exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  // The script prints one JSON object as its last line.
  const auto end = output.find_last_not_of("\r\n");
  const auto begin = end == std::string::npos ? std::string::npos : output.rfind('\n', end);
  const std::string last = end == std::string::npos
                               ? std::string()
                               : output.substr(begin == std::string::npos ? 0 : begin + 1);
  nlohmann::json result = nlohmann::json::parse(last, nullptr, /*allow_exceptions=*/false);
  if (!result.is_object()) {
    return failure("'" + command + "' exited " + std::to_string(exit_code) +
                   " without a JSON line; it printed:\n" + output);
  }
  result["exitCode"] = exit_code;
  return result;
}

}  // namespace qs::mcap_test
