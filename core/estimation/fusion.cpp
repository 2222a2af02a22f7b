#include "core/estimation/fusion.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace qs {
namespace {

bool Usable(const HeightEstimate& e) {
  return e.valid && std::isfinite(e.h_m) && std::isfinite(e.sigma_m) && e.sigma_m > 0;
}

void Symmetrize(Eigen::Matrix2d* P) {
  const double off = 0.5 * ((*P)(0, 1) + (*P)(1, 0));
  (*P)(0, 1) = (*P)(1, 0) = off;
}

std::string Format(const char* fmt, double a, double b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

}  // namespace

void HeightFusionParams::Validate() const {
  auto require = [](bool ok, const char* field, const char* expected) {
    if (!ok) throw std::invalid_argument(std::string("height fusion: ") + field + ": expected " + expected);
  };
  require(std::isfinite(accel_sigma_m_s2) && accel_sigma_m_s2 > 0, "accel_sigma_m_s2", "a value > 0 (m/s^2)");
  require(std::isfinite(accel_input_sigma_m_s2) && accel_input_sigma_m_s2 > 0, "accel_input_sigma_m_s2", "a value > 0 (m/s^2)");
  require(std::isfinite(gate_sigma) && gate_sigma > 0, "gate_sigma", "a value > 0");
  require(std::isfinite(disagreement_sigma) && disagreement_sigma > 0, "disagreement_sigma", "a value > 0");
  require(std::isfinite(max_coast_s) && max_coast_s > 0, "max_coast_s", "a value > 0 (s)");
  require(std::isfinite(initial_velocity_sigma_m_s) && initial_velocity_sigma_m_s > 0, "initial_velocity_sigma_m_s",
          "a value > 0 (m/s)");
  require(reset_after_rejections >= 1, "reset_after_rejections", "an integer >= 1");
}

HeightFusionOutput StepHeightFusion(HeightFusionState* state, std::int64_t t_ns,
                                    const std::vector<HeightEstimate>& measurements,
                                    const std::optional<double>& vertical_accel_m_s2, const HeightFusionParams& p) {
  HeightFusionState& s = *state;
  HeightFusionOutput out;
  out.estimate.t_ns = t_ns;
  out.estimate.source = HeightSource::kFused;

  std::vector<const HeightEstimate*> usable;
  for (const HeightEstimate& e : measurements) {
    SourceReport r;
    r.source = e.source;
    r.valid = Usable(e);
    out.sources.push_back(r);
    if (r.valid) usable.push_back(&e);
  }
  // Disagreement between sources of this step.
  for (std::size_t i = 0; i < usable.size(); ++i) {
    for (std::size_t j = i + 1; j < usable.size(); ++j) {
      const double diff = usable[i]->h_m - usable[j]->h_m;
      const double comb = std::hypot(usable[i]->sigma_m, usable[j]->sigma_m);
      if (std::abs(diff) > p.disagreement_sigma * comb && !out.disagreement) {
        out.disagreement = true;
        out.warning = std::string(HeightSourceName(usable[i]->source)) + " and " + HeightSourceName(usable[j]->source) +
                      Format(" disagree by %.3f m (%.1f combined sigmas)", std::abs(diff), std::abs(diff) / comb);
      }
    }
  }

  auto start = [&]() {
    double w = 0, wh = 0;
    for (const HeightEstimate* e : usable) {
      const double wi = 1.0 / (e->sigma_m * e->sigma_m);
      w += wi;
      wh += wi * e->h_m;
    }
    s.initialized = true;
    s.t_ns = t_ns;
    s.x = Eigen::Vector2d(wh / w, 0.0);
    s.P = Eigen::Matrix2d::Zero();
    s.P(0, 0) = 1.0 / w;
    s.P(1, 1) = p.initial_velocity_sigma_m_s * p.initial_velocity_sigma_m_s;
    s.last_update_ns = t_ns;
    s.rejected_steps = 0;
    for (SourceReport& r : out.sources) r.used = r.valid;
    out.reset = true;
  };

  if (!s.initialized) {
    if (!usable.empty()) start();
  } else {
    // Predict.
    const double dt = 1e-9 * static_cast<double>(t_ns - s.t_ns);
    if (dt > 0 && std::isfinite(dt)) {
      const bool accel = vertical_accel_m_s2.has_value() && std::isfinite(*vertical_accel_m_s2);
      const double a = accel ? *vertical_accel_m_s2 : 0.0;
      const double q = accel ? p.accel_input_sigma_m_s2 : p.accel_sigma_m_s2;
      Eigen::Matrix2d F;
      F << 1, dt, 0, 1;
      Eigen::Vector2d G(0.5 * dt * dt, dt);
      const Eigen::Vector2d x = F * s.x + G * a;
      const Eigen::Matrix2d P = F * s.P * F.transpose() + q * q * G * G.transpose();
      if (x.allFinite() && P.allFinite()) {
        s.x = x;
        s.P = P;
        Symmetrize(&s.P);
        s.t_ns = t_ns;
      }
    }
    // Update, one source at a time.
    bool any_used = false;
    std::size_t k = 0;
    for (std::size_t i = 0; i < measurements.size(); ++i) {
      SourceReport& r = out.sources[i];
      if (!r.valid) continue;
      const HeightEstimate& e = *usable[k++];
      const double R = e.sigma_m * e.sigma_m;
      const double S = s.P(0, 0) + R;
      const double y = e.h_m - s.x(0);
      r.nis = y * y / S;
      if (!(r.nis <= p.gate_sigma * p.gate_sigma)) continue;
      const Eigen::Vector2d K = s.P.col(0) / S;
      const Eigen::Matrix2d IKH = Eigen::Matrix2d::Identity() - K * Eigen::RowVector2d(1, 0);
      const Eigen::Matrix2d P = IKH * s.P * IKH.transpose() + R * K * K.transpose();
      const Eigen::Vector2d x = s.x + K * y;
      if (!x.allFinite() || !P.allFinite()) continue;
      s.x = x;
      s.P = P;
      Symmetrize(&s.P);
      r.used = true;
      any_used = true;
    }
    if (any_used) {
      s.last_update_ns = t_ns;
      s.rejected_steps = 0;
    } else if (!usable.empty()) {
      if (++s.rejected_steps >= p.reset_after_rejections) {
        start();
        if (out.warning.empty()) out.warning = "every source was rejected for several frames: the filter restarted";
      } else if (out.warning.empty()) {
        out.warning = "every source rejected as an outlier this frame";
      }
    }
  }

  const bool fresh = s.initialized && 1e-9 * static_cast<double>(t_ns - s.last_update_ns) <= p.max_coast_s;
  if (fresh && s.x.allFinite() && s.P(0, 0) > 0) {
    out.estimate.valid = true;
    out.estimate.h_m = s.x(0);
    out.estimate.sigma_m = std::sqrt(s.P(0, 0));
    out.velocity_m_s = s.x(1);
  } else {
    out.estimate.reason = s.initialized ? "no accepted height measurement for more than max_coast_s"
                                        : "no valid height measurement yet";
  }
  return out;
}

}  // namespace qs
