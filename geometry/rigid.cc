#include "geometry/rigid.h"

#include <cmath>
#include <sstream>

namespace p4d {

bool IsRigid(const Eigen::Matrix4d& matrix, double tolerance, std::string* why) {
  std::ostringstream reason;
  if (!matrix.allFinite()) {
    reason << "non-finite entries";
  } else if ((matrix.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > tolerance) {
    reason << "last row (" << matrix.row(3) << ") instead of (0 0 0 1)";
  } else {
    const Eigen::Matrix3d rotation = matrix.topLeftCorner<3, 3>();
    const double orthogonality_error =
        (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    const double determinant = rotation.determinant();
    if (orthogonality_error > tolerance) {
      reason << "rotation block not orthonormal (R^T R differs from I by " << orthogonality_error << ")";
    } else if (determinant < 0) {
      reason << "a reflection (rotation determinant " << determinant << ")";
    }
  }
  if (reason.str().empty()) return true;
  if (why != nullptr) *why = reason.str();
  return false;
}

Eigen::Isometry3d ToIsometry(const Eigen::Matrix4d& matrix) {
  Eigen::Isometry3d result = Eigen::Isometry3d::Identity();
  result.linear() = Eigen::Quaterniond(Eigen::Matrix3d(matrix.topLeftCorner<3, 3>())).normalized().toRotationMatrix();
  result.translation() = matrix.topRightCorner<3, 1>();
  return result;
}

Eigen::Isometry3d IsometryFromTranslationQuaternion(const Eigen::Vector3d& translation,
                                                    const Eigen::Quaterniond& rotation) {
  Eigen::Isometry3d result = Eigen::Isometry3d::Identity();
  result.linear() = rotation.normalized().toRotationMatrix();
  result.translation() = translation;
  return result;
}

double RotationDistanceRad(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

double TranslationDistanceM(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}

}  // namespace p4d
