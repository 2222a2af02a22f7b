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
  return std::isfinite(e.sigma_systematic_m) && e.sigma_systematic_m > 0 ? std::min(e.sigma_systematic_m, e.sigma_m) : 0.0;
}

// Its random variance: sigma_m^2 - systematic^2 (exactly sigma_m^2 without a systematic part),
// kept above a small share of sigma_m^2 so that a source all systematic is not taken as exact.
double RandomVariance(const HeightEstimate& e) {
  const double sys = SystematicOf(e);
  return std::max(e.sigma_m * e.sigma_m - sys * sys, 1e-4 * e.sigma_m * e.sigma_m);
}

int SourceIndex(HeightSource s) { return static_cast<int>(s); }

void Symmetrize(Eigen::Matrix3d* P) { *P = 0.5 * (*P + P->transpose()).eval(); }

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
  require(std::isfinite(monocular_bias_prior) && monocular_bias_prior > 0, "monocular_bias_prior", "a value > 0");
  require(std::isfinite(monocular_bias_drift) && monocular_bias_drift >= 0, "monocular_bias_drift", "a value >= 0");
  require(std::isfinite(correlated_error_fraction) && correlated_error_fraction >= 0 && correlated_error_fraction <= 1,
          "correlated_error_fraction", "a value in [0, 1]");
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
    if (!r.valid) r.reason = e.valid ? "not a finite height and sigma" : (e.reason.empty() ? "invalid" : e.reason);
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

  for (const HeightEstimate* e : usable) s.sigma_sys_m[SourceIndex(e->source)] = SystematicOf(*e);
  // Monocular measurements see h + b; the bias gets its prior with the first one.
  for (const HeightEstimate* e : usable) {
    if (e->source != HeightSource::kMonocular) continue;
    s.monocular_sigma_m = e->sigma_m;
    if (!s.bias_initialized) {
      s.bias_initialized = true;
      s.x(2) = 0.0;
      s.P.row(2).setZero();
      s.P.col(2).setZero();
      s.P(2, 2) = std::pow(p.monocular_bias_prior * e->sigma_m, 2);
    }
  }
  const double bias_var = s.bias_initialized ? s.P(2, 2) : 0.0;
  auto start = [&]() {
    // From this step's measurements; the monocular ones only when nothing else is valid.
    bool others = false;
    for (const HeightEstimate* e : usable) others = others || e->source != HeightSource::kMonocular;
    double w = 0, wh = 0;
    Eigen::Vector4d w_sys = Eigen::Vector4d::Zero();
    for (const HeightEstimate* e : usable) {
      const bool mono = e->source == HeightSource::kMonocular;
      if (mono && others) continue;
      const double wi = 1.0 / (RandomVariance(*e) + (mono ? bias_var : 0.0));
      w += wi;
      wh += wi * (e->h_m - (mono ? s.x(2) : 0.0));
      w_sys[SourceIndex(e->source)] += wi;
    }
    s.W_sys.row(0) = (w_sys / w).transpose();
    s.W_sys.row(1).setZero();
    if (!s.bias_initialized) s.W_sys.row(2).setZero();
    s.initialized = true;
    s.t_ns = t_ns;
    s.x(0) = wh / w;
    s.x(1) = 0.0;
    s.P.topLeftCorner<2, 2>().setZero();
    s.P.block<2, 1>(0, 2).setZero();
    s.P.block<1, 2>(2, 0).setZero();
    s.P(0, 0) = 1.0 / w;
    s.P(1, 1) = p.initial_velocity_sigma_m_s * p.initial_velocity_sigma_m_s;
    if (!s.bias_initialized) s.P(2, 2) = 1.0;  // unused until a monocular source appears
    s.last_update_ns = t_ns;
    s.rejected_steps = 0;
    for (std::size_t i = 0; i < measurements.size(); ++i) {
      const bool mono = measurements[i].source == HeightSource::kMonocular;
      out.sources[i].used = out.sources[i].valid && (!mono || !others);
      if (out.sources[i].valid && !out.sources[i].used) out.sources[i].reason = "not used to start the filter";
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
      Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
      F(0, 1) = dt;
      const Eigen::Vector3d G(0.5 * dt * dt, dt, 0.0);
      const Eigen::Vector3d x = F * s.x + G * a;
      Eigen::Matrix3d P = F * s.P * F.transpose() + q * q * G * G.transpose();
      if (s.bias_initialized) P(2, 2) += std::pow(p.monocular_bias_drift * s.monocular_sigma_m, 2) * dt;
      if (x.allFinite() && P.allFinite()) {
        s.x = x;
        s.P = P;
        Symmetrize(&s.P);
        s.t_ns = t_ns;
        s.W_sys = (F * s.W_sys).eval();
      }
    }
    // Update, one source at a time.
    bool any_used = false;
    double info = 0.0;  // sum of 1 / sigma^2 of the accepted measurements
    std::size_t k = 0;
    for (std::size_t i = 0; i < measurements.size(); ++i) {
      SourceReport& r = out.sources[i];
      if (!r.valid) continue;
      const HeightEstimate& e = *usable[k++];
      const double R = RandomVariance(e);
      const bool mono = e.source == HeightSource::kMonocular;
      const Eigen::RowVector3d H(1.0, 0.0, mono ? 1.0 : 0.0);
      const double S = (H * s.P * H.transpose())(0, 0) + R;
      const double y = e.h_m - (H * s.x)(0, 0);
      // The innovation's systematic variance: this source's error less the state's share of all.
      Eigen::RowVector4d c = -(H * s.W_sys);
      c[SourceIndex(e.source)] += 1.0;
      const double S_sys = c.cwiseProduct(s.sigma_sys_m.transpose()).squaredNorm();
      r.nis = y * y / (S + S_sys);
      if (!(r.nis <= p.gate_sigma * p.gate_sigma)) {
        r.reason = Format("rejected: %.1f sigma from the prediction (gate %.1f)", std::sqrt(r.nis), p.gate_sigma);
        continue;
      }
      const Eigen::Vector3d K = s.P * H.transpose() / S;
      const Eigen::Matrix3d IKH = Eigen::Matrix3d::Identity() - K * H;
      const Eigen::Matrix3d P = IKH * s.P * IKH.transpose() + R * K * K.transpose();
      const Eigen::Vector3d x = s.x + K * y;
      if (!x.allFinite() || !P.allFinite()) continue;
      s.x = x;
      s.P = P;
      Symmetrize(&s.P);
      Eigen::Matrix<double, 3, 4> W = IKH * s.W_sys;
      W.col(SourceIndex(e.source)) += K;
      s.W_sys = W;
      r.used = true;
      any_used = true;
      info += 1.0 / (R + (mono ? bias_var : 0.0));
    }
    const double floor_var = p.correlated_error_fraction * p.correlated_error_fraction / info;
    if (any_used && s.P(0, 0) < floor_var) s.P(0, 0) = floor_var;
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
    const double sys = s.W_sys.row(0).cwiseProduct(s.sigma_sys_m.transpose()).norm();
    out.estimate.sigma_m = std::sqrt(s.P(0, 0));
    if (sys > 0 && std::isfinite(sys)) {
      out.estimate.sigma_systematic_m = sys;
      out.estimate.sigma_m = std::hypot(out.estimate.sigma_m, sys);
    }
    out.velocity_m_s = s.x(1);
  } else {
    std::string why;
    for (const SourceReport& r : out.sources) {
      if (r.used) continue;
      why += std::string(why.empty() ? ": " : "; ") + HeightSourceName(r.source) + " " + r.reason;
    }
    out.estimate.reason =
        s.initialized ? Format("no accepted height measurement for %.2f s (max_coast_s %.2f s)",
                               1e-9 * static_cast<double>(t_ns - s.last_update_ns), p.max_coast_s) + why
                      : "no valid height measurement yet" + why;
  }
  return out;
}

}  // namespace qs
