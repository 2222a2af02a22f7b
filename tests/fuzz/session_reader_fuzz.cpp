// Fuzz target: the session-file reader (core/record/session_reader.h), from bytes written to a
// temporary file (SQLite opens files). Either the reader opens it and every query returns or
// counts damage, or it throws an InputError (SessionError) of one line naming the file; never a
// crash, a hang or another exception.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

#include "core/base/input_error.h"
#include "core/record/session_reader.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const char* dir = std::getenv("TMPDIR");
  const std::string path =
      std::string(dir ? dir : "/tmp") + "/qs_fuzz_session_" + std::to_string(getpid()) + ".qsdb";
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    qs::SessionReader reader(path);
    const qs::SessionSummary s = reader.Summarize();
    QS_FUZZ_CHECK(s.frames >= 0 && s.corrupt_messages >= 0);
    if (const auto t = reader.first_frame_t_ns()) {
      reader.ReadFrame(*t);
      reader.ReadFrameAfter(*t);
      reader.ReadEstimates(*t);
      reader.ReadState(*t);
    }
    reader.Events();
    reader.Configs();
  } catch (const qs::InputError& e) {
    const std::string what = e.what();
    QS_FUZZ_CHECK(!what.empty() && what.find('\n') == std::string::npos);
  }
  std::remove(path.c_str());
  std::remove((path + "-journal").c_str());
  std::remove((path + "-wal").c_str());
  std::remove((path + "-shm").c_str());
  return 0;
}
