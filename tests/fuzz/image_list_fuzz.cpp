// Fuzz target: the image list of `height --list` (core/io/image_list.h), from bytes. Either rows
// with non-empty paths, line numbers that increase and angles in [-pi, pi], or an InputError of
// one line naming the list.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/base/input_error.h"
#include "core/io/image_list.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const qs::ImageList list = qs::ParseImageList(text, "list.csv");
    QS_FUZZ_CHECK(!list.rows.empty() && list.rows.size() <= qs::kMaxImageListRows);
    int line = 0;
    for (const qs::ImageListRow& row : list.rows) {
      QS_FUZZ_CHECK(row.line > line && !row.left.empty() && !row.right.empty());
      line = row.line;
      QS_FUZZ_CHECK(list.has_angles ? row.angles_rad.size() >= 3 : row.angles_rad.empty());
      for (double a : row.angles_rad) QS_FUZZ_CHECK(std::isfinite(a) && std::abs(a) <= 3.2);
    }
  } catch (const qs::InputError& e) {
    const std::string what = e.what();
    QS_FUZZ_CHECK(what.rfind("list.csv", 0) == 0 && what.find('\n') == std::string::npos);
  }
  return 0;
}
