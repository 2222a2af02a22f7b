#include "core/frames/frame_pair.h"

namespace qs {

const char* RigName(RigKind rig) { return rig == RigKind::kStereo ? "stereo" : "vergence"; }

bool ParseRigName(const std::string& name, RigKind* rig) {
  for (RigKind r : {RigKind::kStereo, RigKind::kVergence}) {
    if (name == RigName(r)) {
      *rig = r;
      return true;
    }
  }
  return false;
}

FramePair WithoutTruth(FramePair pair) {
  pair.truth.reset();
  pair.vehicle.reset();
  return pair;
}

}  // namespace qs
