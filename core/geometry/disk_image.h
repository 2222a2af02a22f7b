// Ground truth of how a floor disk appears in a camera, computed from the geometry alone (no
// rendering): the projection of its centre, and the area and area centroid of its image, by
// quadrature over the disk of the camera's projection (with distortion) and its Jacobian.
// Accurate to about 1e-6 px for disks that are wholly in front of the camera; the perspective
// image of a disk's centre is not the centroid of its image when the view is oblique, so both
// are reported. ConicImageOfCircle gives the exact ellipse for an undistorted camera, as a
// cross-check.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "core/geometry/camera.h"
#include "core/geometry/rigid_transform.h"

namespace qs {

struct DiskImage {
  bool valid = false;         // every point of the disk projects (in front, inside the lens model)
  bool in_image = false;      // valid and its whole image lies inside the frame
  Eigen::Vector2d center_px = Eigen::Vector2d::Zero();    // projection of the disk's centre
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Zero();  // area centroid of the disk's image
  double area_px2 = 0.0;
  double radius_px = 0.0;     // equivalent radius sqrt(area / pi)
  double depth_m = 0.0;       // z_C of the disk centre
};

// center_W on the floor plane (z_W = 0 for the landmark), disk normal z_W.
DiskImage ImageOfDisk(const PinholeCamera& camera, const RigidTransform& X_WC,
                      const Eigen::Vector3d& center_W, double radius_m);

struct Ellipse {
  Eigen::Vector2d center_px = Eigen::Vector2d::Zero();
  double semi_major_px = 0.0, semi_minor_px = 0.0;
  double area_px2 = 0.0;
};

// Exact image of a circle of the floor in a camera WITHOUT distortion (the distortion of
// `intrinsics` is ignored): the conic H^-T C H^-1. nullopt when the image is not an ellipse.
std::optional<Ellipse> ConicImageOfCircle(const CameraIntrinsics& intrinsics, const RigidTransform& X_WC,
                                          const Eigen::Vector3d& center_W, double radius_m);

// The perspective offset of a floor disk's image, which all three height estimators remove from
// the tracked centroid: a tilted view puts the area centroid of the disk's image off the image of
// its centre. With the disk at the origin of W (normal z_W, radius radius_m) and the camera posed
// relative to it by X_WC, offset_px = (centre of the disk's exact conic image) - (projection of
// the disk's centre), for the camera without distortion; area_px2 is that image's area.
// Subtracting offset_px from a measured centroid gives the image of the disk's centre.
// nullopt when the image is not an ellipse or the centre does not project.
struct DiskPerspective {
  Eigen::Vector2d offset_px = Eigen::Vector2d::Zero();
  double area_px2 = 0.0;
};
std::optional<DiskPerspective> DiskCentroidOffset(const PinholeCamera& camera, const RigidTransform& X_WC,
                                                  double radius_m);

}  // namespace qs
