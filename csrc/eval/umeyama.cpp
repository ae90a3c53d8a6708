#include "fslam/eval/umeyama.h"

#include <Eigen/LU>
#include <Eigen/SVD>

#include "fslam/util/check.h"

namespace fslam::eval {

Eigen::Matrix4d Similarity3::matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = scale * rotation;
  m.topRightCorner<3, 1>() = translation;
  return m;
}

Similarity3 umeyama_alignment(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst, bool with_scale) {
  FSLAM_CHECK(src.cols() == dst.cols(), "umeyama_alignment: src has ", src.cols(), " points, dst ", dst.cols());
  const Eigen::Index n = src.cols();
  FSLAM_CHECK(n >= 3, "umeyama_alignment: needs at least 3 point pairs, got ", n);
  FSLAM_CHECK(src.allFinite() && dst.allFinite(), "umeyama_alignment: non-finite coordinates");
  const Eigen::Vector3d mean_x = src.rowwise().mean();
  const Eigen::Vector3d mean_y = dst.rowwise().mean();
  const Eigen::Matrix3Xd xc = src.colwise() - mean_x;
  const Eigen::Matrix3Xd yc = dst.colwise() - mean_y;
  const double sigma_x = xc.squaredNorm() / static_cast<double>(n);
  const Eigen::Matrix3d cov = yc * xc.transpose() / static_cast<double>(n);
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d d = svd.singularValues();
  FSLAM_CHECK(d(0) > 0 && d(1) > 1e-12 * d(0),
              "umeyama_alignment: degenerate point sets (all points equal or collinear: singular values of the "
              "covariance ",
              d(0), ", ", d(1), ", ", d(2), ")");
  Eigen::Matrix3d s = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d& u = svd.matrixU();
  const Eigen::Matrix3d& v = svd.matrixV();
  if (u.determinant() * v.determinant() < 0.0) s(2, 2) = -1.0;
  Similarity3 out;
  out.rotation = u * s * v.transpose();
  out.scale = with_scale ? (d.asDiagonal() * s).trace() / sigma_x : 1.0;
  out.translation = mean_y - out.scale * (out.rotation * mean_x);
  return out;
}

Alignment parse_alignment(const std::string& name) {
  if (name == "none") return Alignment::kNone;
  if (name == "se3") return Alignment::kSE3;
  if (name == "sim3") return Alignment::kSim3;
  if (name == "scale") return Alignment::kScale;
  throw Error("unknown alignment '" + name + "' (expected none, se3, sim3 or scale)");
}

std::string to_string(Alignment alignment) {
  switch (alignment) {
    case Alignment::kNone:
      return "none";
    case Alignment::kSE3:
      return "se3";
    case Alignment::kSim3:
      return "sim3";
    case Alignment::kScale:
      return "scale";
  }
  return "?";
}

Similarity3 fit_alignment(const Eigen::Matrix3Xd& est, const Eigen::Matrix3Xd& ref, Alignment alignment, int n_align) {
  if (alignment == Alignment::kNone) return Similarity3{};
  FSLAM_CHECK(est.cols() == ref.cols(), "fit_alignment: ", est.cols(), " estimated vs ", ref.cols(),
              " reference points");
  Eigen::Index n = est.cols();
  if (n_align >= 0) {
    FSLAM_CHECK(n_align <= n, "fit_alignment: n_align ", n_align, " exceeds the ", n, " associated pairs");
    n = n_align;
  }
  const Similarity3 fit = umeyama_alignment(est.leftCols(n), ref.leftCols(n), alignment != Alignment::kSE3);
  if (alignment != Alignment::kScale) return fit;
  Similarity3 scale_only;
  scale_only.scale = fit.scale;
  return scale_only;
}

}  // namespace fslam::eval
