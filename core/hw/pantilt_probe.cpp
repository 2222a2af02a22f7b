#include "core/hw/pantilt_probe.h"

#include <chrono>
#include <variant>

#include "core/hw/pantilt_protocol.h"

namespace qs {

int ProbePanTiltProtocol(HidTransport& transport, int timeout_ms) {
  using Clock = std::chrono::steady_clock;
  const pantilt::Report request = pantilt::Encode(pantilt::Message{pantilt::IdentifyRequest{}}, 0);
  if (transport.Write(request.data(), request.size()) != static_cast<int>(request.size())) return 0;
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  std::uint8_t buffer[kHidReportSize + 1];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) return 0;
    const int n = transport.Read(buffer, sizeof buffer, static_cast<int>(left));
    if (n < 0) return 0;
    if (n == 0) continue;
    const pantilt::Decoded d = pantilt::Decode(buffer, static_cast<std::size_t>(n), pantilt::Direction::kToHost);
    // The version byte is checked by Decode: a valid identify is this protocol's version.
    if (d.ok() && std::holds_alternative<pantilt::Identify>(d.message)) return pantilt::kPanTiltProtocolVersion;
  }
}

}  // namespace qs
