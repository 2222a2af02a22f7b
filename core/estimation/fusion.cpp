#include "core/estimation/fusion.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace qs {
namespace {

bool Usable(const HeightEstimate& e) {
  return e.valid && std::isfinite(e.h_m) && std::isfinite(e.sigma_m) && e.sigma_m > 0;
}

// The systematic part of a usable estimate, within [0, sigma_m].
double SystematicOf(const HeightEstimate& e) {
  return std::isfinite(e.sigma_systematic_m) && e.sigma_systematic_m > 0
             ? std::min(e.sigma_systematic_m, e.sigma_m)
             : 0.0;
}

// Its random variance: sigma_m^2 - systematic^2 (exactly sigma_m^2 without a systematic part),
// kept above a small share of sigma_m^2 so that a source all systematic is not taken as exact.
double RandomVariance(const HeightEstimate& e) {
  const double sys = SystematicOf(e);
  return std::max(e.sigma_m * e.sigma_m - sys * sys, 1e-4 * e.sigma_m * e.sigma_m);
}

using Vector = HeightFusionState::Vector;
using Matrix = HeightFusionState::Matrix;
using RowVector = Eigen::Matrix<double, 1, HeightFusionState::kN>;

// The state component of a source's bias, or -1 (fused).
int BiasIndex(HeightSource s) {
  switch (s) {
    case HeightSource::kMonocular:
      return HeightFusionState::kMonocularBias;
    case HeightSource::kStereo:
      return HeightFusionState::kStereoBias;
    case HeightSource::kVergence:
      return HeightFusionState::kVergenceBias;
    case HeightSource::kFused:
      break;
  }
  return -1;
}

// Whether state component k is a bias the filter carries now.
bool HasBias(const HeightFusionState& s, int k) {
  if (k == HeightFusionState::kMonocularBias) return s.bias_initialized;
  if (k == HeightFusionState::kStereoBias || k == HeightFusionState::kVergenceBias)
    return s.bias_scale_m[k - HeightFusionState::kMonocularBias] > 0;
  return false;
}

// What the monocular bias's random walk is in proportion to: its systematic sigma when the source
// reports one, else its sigma.
double MonocularBiasUnit(const HeightFusionState& s) {
  const double scale = s.bias_scale_m[0];
  return scale > 0 ? scale : s.monocular_sigma_m;
}

void Symmetrize(Matrix* P) {
  *P = 0.5 * (*P + P->transpose()).eval();
}

// A bias state follows its source's systematic sigma (see the header); the monocular one only
// while its source reports a systematic part (otherwise it keeps the prior of its first sigma).
void ScaleBias(HeightFusionState* s, const HeightEstimate& e) {
  const int k = BiasIndex(e.source);
  if (k < 0) return;
  double& scale = s->bias_scale_m[k - HeightFusionState::kMonocularBias];
  const double sys = SystematicOf(e);
  if (sys == scale || (k == HeightFusionState::kMonocularBias && sys == 0)) return;
  if (scale > 0) {
    const double r = sys / scale;
    s->x(k) *= r;
    s->P.row(k) *= r;
    s->P.col(k) *= r;
  } else {  // a new bias state: 0, with the source's systematic variance
    s->x(k) = 0.0;
    s->P.row(k).setZero();
    s->P.col(k).setZero();
    s->P(k, k) = sys * sys;
  }
  scale = sys;
  if (k == HeightFusionState::kMonocularBias) s->bias_initialized = true;
}

std::string Format(const char* fmt, double a, double b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

}  // namespace

void HeightFusionParams::Validate() const {
  auto require = [](bool ok, const char* field, const char* expected) {
    if (!ok)
      throw std::invalid_argument(std::string("height fusion: ") + field + ": expected " +
                                  expected);
  };
  require(std::isfinite(accel_sigma_m_s2) && accel_sigma_m_s2 > 0, "accel_sigma_m_s2",
          "a value > 0 (m/s^2)");
  require(std::isfinite(accel_input_sigma_m_s2) && accel_input_sigma_m_s2 > 0,
          "accel_input_sigma_m_s2", "a value > 0 (m/s^2)");
  require(std::isfinite(gate_sigma) && gate_sigma > 0, "gate_sigma", "a value > 0");
  require(std::isfinite(disagreement_sigma) && disagreement_sigma > 0, "disagreement_sigma",
          "a value > 0");
  require(std::isfinite(max_coast_s) && max_coast_s > 0, "max_coast_s", "a value > 0 (s)");
  require(std::isfinite(initial_velocity_sigma_m_s) && initial_velocity_sigma_m_s > 0,
          "initial_velocity_sigma_m_s", "a value > 0 (m/s)");
  require(std::isfinite(monocular_bias_prior) && monocular_bias_prior > 0, "monocular_bias_prior",
          "a value > 0");
  require(std::isfinite(monocular_bias_drift) && monocular_bias_drift >= 0, "monocular_bias_drift",
          "a value >= 0");
  require(std::isfinite(correlated_error_fraction) && correlated_error_fraction >= 0 &&
              correlated_error_fraction <= 1,
          "correlated_error_fraction", "a value in [0, 1]");
  require(reset_after_rejections >= 1, "reset_after_rejections", "an integer >= 1");
}

HeightFusionOutput StepHeightFusion(HeightFusionState* state, std::int64_t t_ns,
                                    const std::vector<HeightEstimate>& measurements,
                                    const std::optional<double>& vertical_accel_m_s2,
                                    const HeightFusionParams& p) {
  using St = HeightFusionState;
  HeightFusionState& s = *state;
  HeightFusionOutput out;
  out.estimate.t_ns = t_ns;
  out.estimate.source = HeightSource::kFused;

  std::vector<const HeightEstimate*> usable;
  for (const HeightEstimate& e : measurements) {
    SourceReport r;
    r.source = e.source;
    r.valid = Usable(e);
    if (!r.valid)
      r.reason =
          e.valid ? "not a finite height and sigma" : (e.reason.empty() ? "invalid" : e.reason);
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
        out.warning = std::string(HeightSourceName(usable[i]->source)) + " and " +
                      HeightSourceName(usable[j]->source) +
                      Format(" disagree by %.3f m (%.1f combined sigmas)", std::abs(diff),
                             std::abs(diff) / comb);
      }
    }
  }

  // The bias states follow their sources' systematic sigma; a monocular source without one gives
  // its bias the prior of its first sigma (times monocular_bias_prior).
  for (const HeightEstimate* e : usable) {
    ScaleBias(&s, *e);
    if (e->source != HeightSource::kMonocular) continue;
    s.monocular_sigma_m = e->sigma_m;
    if (!s.bias_initialized) {
      s.bias_initialized = true;
      s.x(St::kMonocularBias) = 0.0;
      s.P.row(St::kMonocularBias).setZero();
      s.P.col(St::kMonocularBias).setZero();
      s.P(St::kMonocularBias, St::kMonocularBias) =
          std::pow(p.monocular_bias_prior * e->sigma_m, 2);
    }
  }
  // Each source's bias variance (0 without a bias state).
  auto bias_var = [&](const HeightEstimate& e) {
    return HasBias(s, BiasIndex(e.source)) ? s.P(BiasIndex(e.source), BiasIndex(e.source)) : 0.0;
  };
  auto start = [&]() {
    // From this step's measurements, each less its bias estimate; the monocular ones only when
    // nothing else is valid. h0 = sum_i a_i (z_i - b_i) with a_i = w_i / sum w, w_i = 1 / (R_i +
    // P_bibi); its covariance with the biases follows exactly (the biases keep theirs).
    bool others = false;
    for (const HeightEstimate* e : usable) others = others || e->source != HeightSource::kMonocular;
    double w = 0, wh = 0, wwR = 0;  // sum w_i, sum w_i (z_i - b_i), sum w_i^2 R_i
    Vector a = Vector::Zero();      // sum w_i over each bias component, then / sum w
    for (const HeightEstimate* e : usable) {
      if (e->source == HeightSource::kMonocular && others) continue;
      const int k = BiasIndex(e->source);
      const double R = RandomVariance(*e), bv = bias_var(*e), wi = 1.0 / (R + bv);
      w += wi;
      wh += wi * (e->h_m - (k >= 0 ? s.x(k) : 0.0));
      wwR += wi * wi * R;
      if (bv > 0) a(k) += wi;
    }
    a /= w;
    const double random_var = wwR / (w * w);
    s.initialized = true;
    s.t_ns = t_ns;
    s.x(St::kH) = wh / w;
    s.x(St::kV) = 0.0;
    const RowVector Pab = a.transpose() * s.P;  // rows kH, kV of a are 0
    s.P.row(St::kH) = -Pab;
    s.P.col(St::kH) = -Pab.transpose();
    s.P.row(St::kV).setZero();
    s.P.col(St::kV).setZero();
    s.P(St::kH, St::kH) = random_var + Pab.dot(a);
    s.P(St::kV, St::kV) = p.initial_velocity_sigma_m_s * p.initial_velocity_sigma_m_s;
    if (!s.bias_initialized) {  // unused until a monocular source appears
      s.P.row(St::kMonocularBias).setZero();
      s.P.col(St::kMonocularBias).setZero();
      s.P(St::kMonocularBias, St::kMonocularBias) = 1.0;
    }
    Symmetrize(&s.P);
    s.last_update_ns = t_ns;
    s.rejected_steps = 0;
    for (std::size_t i = 0; i < measurements.size(); ++i) {
      const bool mono = measurements[i].source == HeightSource::kMonocular;
      out.sources[i].used = out.sources[i].valid && (!mono || !others);
      if (out.sources[i].valid && !out.sources[i].used)
        out.sources[i].reason = "not used to start the filter";
      if (out.sources[i].used) out.sources[i].reason.clear();
    }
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
      Matrix F = Matrix::Identity();
      F(St::kH, St::kV) = dt;
      Vector G = Vector::Zero();
      G(St::kH) = 0.5 * dt * dt;
      G(St::kV) = dt;
      const Vector x = F * s.x + G * a;
      Matrix P = F * s.P * F.transpose() + q * q * G * G.transpose();
      if (s.bias_initialized)
        P(St::kMonocularBias, St::kMonocularBias) +=
            std::pow(p.monocular_bias_drift * MonocularBiasUnit(s), 2) * dt;
      if (x.allFinite() && P.allFinite()) {
        s.x = x;
        s.P = P;
        Symmetrize(&s.P);
        s.t_ns = t_ns;
      }
    }
    // Update, one source at a time.
    bool any_used = false;
    // sum of 1 / R of the accepted measurements (plus a monocular bias's prior variance while it
    // has no systematic sigma to follow): the floor below is on the errors the filter takes as
    // white; the biases are states, their uncertainty is in P.
    double info = 0.0;
    std::size_t k = 0;
    for (std::size_t i = 0; i < measurements.size(); ++i) {
      SourceReport& r = out.sources[i];
      if (!r.valid) continue;
      const HeightEstimate& e = *usable[k++];
      const double R = RandomVariance(e);
      const double prior_bias_var =
          e.source == HeightSource::kMonocular && s.bias_scale_m[0] == 0 ? bias_var(e) : 0.0;
      RowVector H = RowVector::Zero();
      H(St::kH) = 1.0;
      const int b = BiasIndex(e.source);
      if (HasBias(s, b)) H(b) = 1.0;
      const double S = (H * s.P * H.transpose())(0, 0) + R;
      const double y = e.h_m - (H * s.x)(0, 0);
      r.nis = y * y / S;
      if (!(r.nis <= p.gate_sigma * p.gate_sigma)) {
        r.reason = Format("rejected: %.1f sigma from the prediction (gate %.1f)", std::sqrt(r.nis),
                          p.gate_sigma);
        continue;
      }
      const Vector K = s.P * H.transpose() / S;
      const Matrix IKH = Matrix::Identity() - K * H;
      const Matrix P = IKH * s.P * IKH.transpose() + R * K * K.transpose();
      const Vector x = s.x + K * y;
      if (!x.allFinite() || !P.allFinite()) continue;
      s.x = x;
      s.P = P;
      Symmetrize(&s.P);
      r.used = true;
      any_used = true;
      info += 1.0 / (R + prior_bias_var);
    }
    const double floor_var = p.correlated_error_fraction * p.correlated_error_fraction / info;
    if (any_used && s.P(St::kH, St::kH) < floor_var) s.P(St::kH, St::kH) = floor_var;
    if (any_used) {
      s.last_update_ns = t_ns;
      s.rejected_steps = 0;
    } else if (!usable.empty()) {
      if (++s.rejected_steps >= p.reset_after_rejections) {
        start();
        if (out.warning.empty())
          out.warning = "every source was rejected for several frames: the filter restarted";
      } else if (out.warning.empty()) {
        out.warning = "every source rejected as an outlier this frame";
      }
    }
  }

  // Each source's bias estimate.
  for (SourceReport& r : out.sources) {
    const int b = BiasIndex(r.source);
    if (!HasBias(s, b) || !std::isfinite(s.x(b)) || !(s.P(b, b) >= 0)) continue;
    r.bias_m = s.x(b);
    r.bias_sigma_m = std::sqrt(s.P(b, b));
  }

  const bool fresh =
      s.initialized && 1e-9 * static_cast<double>(t_ns - s.last_update_ns) <= p.max_coast_s;
  if (fresh && s.x.allFinite() && s.P(St::kH, St::kH) > 0) {
    out.estimate.valid = true;
    out.estimate.h_m = s.x(St::kH);
    out.estimate.sigma_m = std::sqrt(s.P(St::kH, St::kH));
    // The floor no number of frames removes: a perfect mix of the systematic errors of the
    // sources used this step (of those usable when none was used); 0 when one has none.
    auto systematic_floor = [&](bool used_only, bool* any) {
      double info_sys = 0.0;
      std::size_t u = 0;
      for (std::size_t i = 0; i < measurements.size(); ++i) {
        if (!out.sources[i].valid) continue;
        const double sys = SystematicOf(*usable[u++]);
        if (used_only && !out.sources[i].used) continue;
        *any = true;
        if (!(sys > 0)) return 0.0;
        info_sys += 1.0 / (sys * sys);
      }
      return info_sys > 0 ? 1.0 / std::sqrt(info_sys) : 0.0;
    };
    bool any_used_now = false, any_usable = false;
    double sys = systematic_floor(true, &any_used_now);
    if (!any_used_now) sys = systematic_floor(false, &any_usable);
    // (Only a bound for a steady geometry: while the height changes, biases that scale
    // differently with it, stereo's Z^2 and a focal length's Z, become separable, and P_hh can
    // go below it.)
    if (sys > 0) out.estimate.sigma_systematic_m = std::min(sys, out.estimate.sigma_m);
    out.velocity_m_s = s.x(St::kV);
  } else {
    std::string why;
    for (const SourceReport& r : out.sources) {
      if (r.used) continue;
      why += std::string(why.empty() ? ": " : "; ") + HeightSourceName(r.source) + " " + r.reason;
    }
    out.estimate.reason =
        s.initialized ? Format("no accepted height measurement for %.2f s (max_coast_s %.2f s)",
                               1e-9 * static_cast<double>(t_ns - s.last_update_ns), p.max_coast_s) +
                            why
                      : "no valid height measurement yet" + why;
  }
  return out;
}

}  // namespace qs
