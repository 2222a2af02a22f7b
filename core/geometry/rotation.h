// Rotations: Z-Y-X Euler angles (yaw psi, pitch theta, roll phi) and checked rotation matrices.
//
// Convention: R_WB = Rz(yaw) * Ry(pitch) * Rx(roll). A vector expressed in the body frame B maps
// to the world frame W as v_W = R_WB * v_B. Angles are in radians; roll and yaw in (-pi, pi],
// pitch in [-pi/2, pi/2].
//
// Errata: the seed paper's eq. 7 writes this same Z-Y-X matrix but swaps the names of roll and
// yaw (its phi plays yaw and its psi plays roll: its first column, cos(phi)cos(theta),
// sin(phi)cos(theta), -sin(theta), is the yaw column). We name the angles as above everywhere.
//
// At gimbal lock (|pitch| = pi/2) only yaw - roll (pitch = +pi/2) or yaw + roll (pitch = -pi/2)
// is observable; EulerZyxFromRotation then reports roll = 0 and puts the whole rotation in yaw.
#pragma once

#include <Eigen/Core>

namespace qs {

struct EulerZyx {
  double roll = 0.0;   // phi, about body x (rad)
  double pitch = 0.0;  // theta, about the intermediate y (rad)
  double yaw = 0.0;    // psi, about world z (rad)
};

// R = Rz(yaw) * Ry(pitch) * Rx(roll).
Eigen::Matrix3d RotationFromEulerZyx(const EulerZyx& e);

// Inverse of RotationFromEulerZyx for a proper rotation (see the gimbal-lock note above).
// Precondition: IsRotation(R).
EulerZyx EulerZyxFromRotation(const Eigen::Matrix3d& R);

// Elementary rotations about the coordinate axes (right-handed, angle in rad).
Eigen::Matrix3d RotX(double angle);
Eigen::Matrix3d RotY(double angle);
Eigen::Matrix3d RotZ(double angle);

// True when R is orthonormal with determinant +1 within tol (max abs entry of R^T R - I).
bool IsRotation(const Eigen::Matrix3d& R, double tol = 1e-9);

// Lossy: the rotation nearest to M in the Frobenius norm (SVD). Throws std::invalid_argument
// when M is singular or not finite.
Eigen::Matrix3d FitToRotation(const Eigen::Matrix3d& M);

// Skew-symmetric matrix [v]x such that [v]x * u = v.cross(u).
Eigen::Matrix3d Skew(const Eigen::Vector3d& v);

}  // namespace qs
