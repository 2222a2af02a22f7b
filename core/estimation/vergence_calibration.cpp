#include "core/estimation/vergence_calibration.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>

namespace qs {
namespace {

using Params = Eigen::Matrix<double, 5, 1>;  // offsets pan1 tilt1 pan2 tilt2, D

VergenceRig WithSeparation(const VergenceRig& nominal, double D) {
  VergenceRig rig = nominal;
  const double D0 = nominal.separation_m();
  rig.head1.p_SH = nominal.head1.p_SH * (D / D0);
  rig.head2.p_SH = nominal.head2.p_SH * (D / D0);
  return rig;
}

bool Residuals(const VergenceRig& nominal, const std::vector<VergenceFixation>& fx, const std::vector<Eigen::Vector2d>& obs,
               const Params& x, Eigen::VectorXd* r) {
  const VergenceRig rig = WithSeparation(nominal, x[4]);
  r->resize(static_cast<Eigen::Index>(4 * fx.size()));
  for (std::size_t k = 0; k < fx.size(); ++k) {
    const HeadAngles& m = fx[k].measured;
    const JointAngles q1{m.head1.pan_rad - x[0], m.head1.tilt_rad - x[1]};
    const JointAngles q2{m.head2.pan_rad - x[2], m.head2.tilt_rad - x[3]};
    const Eigen::Vector3d p1 = rig.head1.X_SC(q1).inverse() * fx[k].p_SQ;
    const Eigen::Vector3d p2 = rig.head2.X_SC(q2).inverse() * fx[k].p_SQ;
    if (!(p1.z() > 0) || !(p2.z() > 0)) return false;
    r->segment<2>(static_cast<Eigen::Index>(4 * k)) = p1.head<2>() / p1.z() - obs[2 * k];
    r->segment<2>(static_cast<Eigen::Index>(4 * k + 2)) = p2.head<2>() / p2.z() - obs[2 * k + 1];
  }
  return r->allFinite();
}

}  // namespace

VergenceRig VergenceCalibration::Apply(const VergenceRig& nominal) const { return WithSeparation(nominal, separation_m); }

HeadAngles VergenceCalibration::Correct(const HeadAngles& m) const {
  return {{m.head1.pan_rad - offsets_rad[0], m.head1.tilt_rad - offsets_rad[1]},
          {m.head2.pan_rad - offsets_rad[2], m.head2.tilt_rad - offsets_rad[3]}};
}

VergenceCalibration CalibrateVergence(const VergenceRig& nominal, const std::vector<VergenceFixation>& fixations) {
  VergenceCalibration out;
  if (fixations.size() < 2) {
    out.reason = "need at least two fixations (at two or more distances)";
    return out;
  }
  const PinholeCamera cam(nominal.camera);
  std::vector<Eigen::Vector2d> obs;
  for (std::size_t k = 0; k < fixations.size(); ++k) {
    for (const Eigen::Vector2d& px : {fixations[k].pixel1, fixations[k].pixel2}) {
      const auto ray = cam.PixelRay(px);
      if (!ray || !fixations[k].p_SQ.allFinite()) {
        out.reason = "fixation " + std::to_string(k + 1) + ": the centroid cannot be undistorted or the target is not finite";
        return out;
      }
      obs.push_back(ray->head<2>() / ray->z());
    }
  }
  Params x;
  x << 0, 0, 0, 0, nominal.separation_m();
  Eigen::VectorXd r;
  if (!Residuals(nominal, fixations, obs, x, &r)) {
    out.reason = "a target is behind a head camera at the nominal geometry";
    return out;
  }
  double lambda = 1e-6;
  Eigen::MatrixXd J(r.size(), 5);
  auto jacobian = [&](const Params& at, Eigen::MatrixXd* Jo) {
    Eigen::VectorXd rp, rm;
    for (int i = 0; i < 5; ++i) {
      const double h = i < 4 ? 1e-7 : 1e-7 * std::max(1.0, std::abs(at[4]));
      Params xp = at, xm = at;
      xp[i] += h;
      xm[i] -= h;
      if (!Residuals(nominal, fixations, obs, xp, &rp) || !Residuals(nominal, fixations, obs, xm, &rm)) return false;
      Jo->col(i) = (rp - rm) / (2 * h);
    }
    return true;
  };
  bool converged = false;
  for (out.iterations = 1; out.iterations <= 100; ++out.iterations) {
    if (!jacobian(x, &J)) {
      out.reason = "the model left its valid range during the fit";
      return out;
    }
    const Eigen::Matrix<double, 5, 5> JtJ = J.transpose() * J;
    const Eigen::FullPivLU<Eigen::Matrix<double, 5, 5>> lu(JtJ);
    if (lu.rank() < 5 || lu.rcond() < 1e-14) {
      out.reason = "the fixations do not determine the offsets and D (use targets at two or more distances)";
      return out;
    }
    const double cost = r.squaredNorm();
    bool improved = false;
    for (int tries = 0; tries < 20 && !improved; ++tries) {
      Eigen::Matrix<double, 5, 5> A = JtJ;
      A.diagonal() *= 1.0 + lambda;
      const Params step = A.ldlt().solve(-J.transpose() * r);
      Eigen::VectorXd r_new;
      if (step.allFinite() && Residuals(nominal, fixations, obs, x + step, &r_new) && r_new.squaredNorm() <= cost) {
        x += step;
        r = r_new;
        lambda = std::max(1e-12, lambda * 0.1);
        improved = true;
        if (step.head<4>().norm() < 1e-12 && std::abs(step[4]) < 1e-12) converged = true;
      } else {
        lambda *= 10;
      }
    }
    if (!improved) converged = true;  // at a minimum to within the damping
    if (converged) break;
  }
  if (!converged || !(x[4] > 0)) {
    out.reason = "the fit did not converge";
    return out;
  }
  jacobian(x, &J);
  const Eigen::Index n = r.size();
  const double dof = std::max<Eigen::Index>(1, n - 5);
  const double s2 = r.squaredNorm() / static_cast<double>(dof);
  const Eigen::Matrix<double, 5, 5> cov = (J.transpose() * J).inverse() * s2;
  for (int i = 0; i < 5; ++i) out.sigma[static_cast<std::size_t>(i)] = std::sqrt(std::max(0.0, cov(i, i)));
  for (int i = 0; i < 4; ++i) out.offsets_rad[static_cast<std::size_t>(i)] = x[i];
  out.separation_m = x[4];
  out.residuals_rad.assign(r.data(), r.data() + n);
  out.rms_residual_rad = std::sqrt(r.squaredNorm() / static_cast<double>(n));
  out.valid = true;
  return out;
}

}  // namespace qs
