// Mixer: turns a wrench request [collective thrust N, torque x, y, z N m (in B)] into rotor speed
// commands through the allocation matrix's pseudo-inverse (quad_params.h), with saturation that
// keeps priorities: thrust first, then roll and pitch torque, then yaw torque.
//
// Saturation works on squared speeds, where the allocation is linear: the thrust is clamped to
// what the rotors can give with zero torque; the roll/pitch part is then scaled by the largest
// k in [0, 1] that keeps every rotor within [min^2, max^2], and the yaw part likewise on what
// is left. So a saturated mixer never trades thrust for attitude, and never gives a torque
// of the wrong sign. Output speeds are always within [min_speed_radps, max_speed_radps].
//
// Throws: the constructor validates the parameters (std::invalid_argument naming the field).
// Mix never throws; a non-finite request entry counts as 0.
#pragma once

#include <Eigen/Core>

#include "core/dynamics/quad_model.h"
#include "core/dynamics/quad_params.h"

namespace qs {

struct MixerOutput {
  RotorCommands commands;
  Eigen::Vector4d wrench = Eigen::Vector4d::Zero();  // what the commanded speeds give
  double roll_pitch_scale = 1.0;  // fraction of the requested roll/pitch torque delivered
  double yaw_scale = 1.0;         // fraction of the requested yaw torque delivered
  bool thrust_clamped = false;
  bool saturated = false;  // any of the above limited the request
};

class Mixer {
 public:
  explicit Mixer(const QuadParams& params);

  MixerOutput Mix(const Eigen::Vector4d& wrench) const;

  // Collective thrust range at zero torque (N).
  double min_thrust_N() const { return t_min_; }
  double max_thrust_N() const { return t_max_; }
  const Allocation& allocation() const { return alloc_; }

 private:
  Allocation alloc_;
  RotorVector lo2_, hi2_;  // squared speed bounds
  double t_min_ = 0.0, t_max_ = 0.0;
  // The pseudo-inverse's columns and the allocation's rows as flat per-rotor tables, for Mix.
  int n_ = 0;
  double pinv_[4][kMaxRotors] = {}, alloc_rows_[4][kMaxRotors] = {};
};

}  // namespace qs
