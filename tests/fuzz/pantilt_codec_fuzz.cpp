// libFuzzer target of the pan-tilt HID codec (core/hw/pantilt_protocol.h): any bytes decode to a
// message or an error, in both directions, without UB; whatever decodes encodes back to the same
// 64 bytes and decodes again to the same message and sequence number.
// Seed corpus: tests/fuzz/corpus/pantilt (one valid report of every type, kept equal to the
// encoder's output by PanTiltProtocol.SeedCorpusHoldsOneValidReportOfEveryType).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "core/hw/pantilt_protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace qs::pantilt;
  for (Direction d : {Direction::kToDevice, Direction::kToHost}) {
    const Decoded first = Decode(data, size, d);
    if (!first.ok()) {
      if (first.detail.empty()) std::abort();  // every drop says why
      continue;
    }
    const Report again = Encode(first.message, first.sequence);
    if (size != again.size() || std::memcmp(again.data(), data, size) != 0) std::abort();
    const Decoded second = Decode(again.data(), again.size(), d);
    if (!second.ok() || second.sequence != first.sequence || !(second.message == first.message))
      std::abort();
  }
  return 0;
}
