// Rigid transforms. A transform is named `target_from_source`: it maps a point expressed in the source frame to
// the target frame, `point_in_world = world_from_camera * point_in_camera`. Transforms are Eigen::Isometry3d
// (rotation + translation, metres).
#pragma once

#include <string>

#include <Eigen/Geometry>

namespace p4d {

// Checks that a 4x4 matrix is a rigid transform: last row (0 0 0 1), rotation block orthonormal with
// determinant +1, all within `tolerance`. On failure returns false and describes what was found in `why`
// ("rotation columns not orthonormal (max error 0.2)", "determinant -1", ...).
bool IsRigid(const Eigen::Matrix4d& matrix, double tolerance, std::string* why);

// Builds an isometry from a matrix that passed IsRigid, re-orthonormalising the rotation so that small rounding
// in a text file does not accumulate.
Eigen::Isometry3d ToIsometry(const Eigen::Matrix4d& matrix);

// Translation (x y z, metres) and unit quaternion (qx qy qz qw), the TUM trajectory convention.
Eigen::Isometry3d IsometryFromTranslationQuaternion(const Eigen::Vector3d& translation,
                                                    const Eigen::Quaterniond& rotation);

// Angle of the relative rotation between two transforms, radians, and distance between their translations.
double RotationDistanceRad(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);
double TranslationDistanceM(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);

}  // namespace p4d
