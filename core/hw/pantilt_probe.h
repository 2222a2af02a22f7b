// Whether an open HID device is a quadsight pan-tilt controller: sends an identify request
// (docs/pantilt_hid.md) and waits for the identify reply, skipping the status reports that may
// come first. For `quadsight-cli devices` and the Devices panel (ListHidDevices' probe).
//
// Returns the reply's protocol version (> 0), or 0 when no valid reply came within timeout_ms
// (not ours, other firmware, or a device that does not answer). Never throws; blocks up to
// timeout_ms (plus one write, which hidapi cannot bound).
#pragma once

#include "core/hw/hid_transport.h"

namespace qs {

int ProbePanTiltProtocol(HidTransport& transport, int timeout_ms = 300);

}  // namespace qs
