#include "cogmap/services/convert.h"

#include <libdeflate.h>

#include <cmath>

namespace cogmap::services {
namespace {

void PoseToArray(const Eigen::Isometry3d& T, std::array<double, 12>* a) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) (*a)[r * 4 + c] = T.matrix()(r, c);
}

Eigen::Isometry3d PoseFromArray(const std::array<double, 12>& a) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) T.matrix()(r, c) = a[r * 4 + c];
  return T;
}

template <typename Container>
bool AllFinite(const Container& v) {
  for (auto x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

void CopyImage(const cv::Mat& img, std::vector<uint8_t>* out) {
  out->resize(img.total());
  if (img.isContinuous()) {
    std::memcpy(out->data(), img.data, img.total());
  } else {
    for (int r = 0; r < img.rows; ++r)
      std::memcpy(out->data() + r * img.cols, img.ptr(r), img.cols);
  }
}

template <typename Container>
bool AnyNan(const Container& v) {
  for (auto x : v)
    if (std::isnan(x)) return true;
  return false;
}

}  // namespace

msg::Header MakeHeader(std::uint64_t frame_seq, std::int64_t t_ns, const std::string& source) {
  msg::Header h;
  h.frame_seq(frame_seq);
  h.stamp_ns(t_ns);
  h.source(source);
  return h;
}

// libdeflate's CRC-32 is zlib's (same polynomial and values) but folds with PCLMULQDQ: the
// player and every frame reader (VO's critical path among them) checksum ~1 MB per frame.
std::uint32_t Crc32(const cv::Mat& left, const cv::Mat& right) {
  std::uint32_t crc = 0;
  for (const cv::Mat* img : {&left, &right}) {
    if (img->isContinuous()) {
      crc = libdeflate_crc32(crc, img->data, img->total());
      continue;
    }
    for (int r = 0; r < img->rows; ++r) crc = libdeflate_crc32(crc, img->ptr(r), img->cols);
  }
  return crc;
}

msg::StereoFrame ToMsg(const io::StereoPair& pair, const io::StereoCalib& calib,
                       const std::string& source) {
  msg::StereoFrame m;
  m.header(MakeHeader(pair.frame_seq, pair.t_ns, source));
  m.width(pair.left.cols);
  m.height(pair.left.rows);
  m.fx(calib.fx);
  m.fy(calib.fy);
  m.cx(calib.cx);
  m.cy(calib.cy);
  m.baseline(calib.baseline);
  CopyImage(pair.left, &m.left());
  CopyImage(pair.right, &m.right());
  m.checksum(Crc32(pair.left, pair.right));
  return m;
}

std::string FromMsg(const msg::StereoFrame& m, io::StereoPair* pair, io::StereoCalib* calib) {
  const std::size_t n = static_cast<std::size_t>(m.width()) * m.height();
  if (m.width() == 0 || m.height() == 0 || m.width() > 8192 || m.height() > 8192) {
    return "StereoFrame: bad image size " + std::to_string(m.width()) + "x" +
           std::to_string(m.height());
  }
  if (m.left().size() != n || m.right().size() != n) {
    return "StereoFrame: pixel count does not match width x height";
  }
  if (!(m.fx() > 0) || !(m.baseline() > 0)) return "StereoFrame: bad calibration";
  pair->frame_seq = m.header().frame_seq();
  pair->t_ns = m.header().stamp_ns();
  pair->left =
      cv::Mat(m.height(), m.width(), CV_8UC1, const_cast<uint8_t*>(m.left().data())).clone();
  pair->right =
      cv::Mat(m.height(), m.width(), CV_8UC1, const_cast<uint8_t*>(m.right().data())).clone();
  if (Crc32(pair->left, pair->right) != m.checksum()) return "StereoFrame: checksum mismatch";
  calib->fx = m.fx();
  calib->fy = m.fy();
  calib->cx = m.cx();
  calib->cy = m.cy();
  calib->baseline = m.baseline();
  calib->width = static_cast<int>(m.width());
  calib->height = static_cast<int>(m.height());
  return "";
}

FillResult FillStereo(const msg::StereoFrame& m, std::optional<io::StereoPair>* slot,
                      std::optional<io::StereoCalib>* calib) {
  io::StereoPair pair;
  io::StereoCalib c;
  std::string err = FromMsg(m, &pair, &c);
  if (!err.empty()) return FillResult::Malformed(std::move(err));
  if (slot->has_value()) return FillResult::Duplicate();
  *slot = std::move(pair);
  if (calib) *calib = c;
  return FillResult::Stored();
}

msg::Odometry ToMsg(const Odometry& o, const std::string& source) {
  msg::Odometry m;
  m.header(MakeHeader(o.frame_seq, o.t_ns, source));
  m.dt(o.dt);
  m.v(o.v);
  m.omega(o.omega);
  PoseToArray(o.T_prev_cur, &m.T_prev_cur());
  m.status(static_cast<uint8_t>(o.status));
  m.quality(o.quality);
  m.oracle(o.oracle);
  return m;
}

std::string FromMsg(const msg::Odometry& m, Odometry* o) {
  if (!std::isfinite(m.dt()) || !std::isfinite(m.v()) || !std::isfinite(m.omega()) || m.dt() < 0) {
    return "Odometry: non-finite or negative values";
  }
  if (m.status() > static_cast<uint8_t>(OdometryStatus::kBadInput)) return "Odometry: bad status";
  if (!AllFinite(m.T_prev_cur()) || !std::isfinite(m.quality())) {
    return "Odometry: non-finite T_prev_cur or quality";
  }
  o->frame_seq = m.header().frame_seq();
  o->t_ns = m.header().stamp_ns();
  o->dt = m.dt();
  o->v = m.v();
  o->omega = m.omega();
  o->T_prev_cur = PoseFromArray(m.T_prev_cur());
  o->status = static_cast<OdometryStatus>(m.status());
  o->quality = m.quality();
  o->oracle = m.oracle();
  return "";
}

msg::ViewActivation ToMsg(const ViewActivation& v, const std::string& source) {
  msg::ViewActivation m;
  m.header(MakeHeader(v.frame_seq, v.t_ns, source));
  m.view_id(v.view_id);
  m.novel(v.novel);
  m.score(v.score);
  m.second_score(v.second_score);
  m.valid(v.valid);
  m.verified(v.verified);
  m.view_frame_seq(v.view_frame_seq);
  PoseToArray(v.T_view_cur, &m.T_view_cur());
  m.inliers(v.inliers);
  Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(m.covariance().data()) = v.covariance;
  return m;
}

std::string FromMsg(const msg::ViewActivation& m, ViewActivation* v) {
  // NaN only: a score of +inf ("no competitor") is a value the local view cells may send.
  if (std::isnan(m.score()) || std::isnan(m.second_score()) || AnyNan(m.T_view_cur()) ||
      AnyNan(m.covariance())) {
    return "ViewActivation: NaN score, pose or covariance";
  }
  v->frame_seq = m.header().frame_seq();
  v->t_ns = m.header().stamp_ns();
  v->view_id = m.view_id();
  v->novel = m.novel();
  v->score = m.score();
  v->second_score = m.second_score();
  v->valid = m.valid();
  v->verified = m.verified();
  v->view_frame_seq = m.view_frame_seq();
  v->T_view_cur = PoseFromArray(m.T_view_cur());
  v->inliers = m.inliers();
  v->covariance =
      Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(m.covariance().data());
  return "";
}

msg::BvcActivation ToMsg(const bvc::BvcActivation& a, const std::string& source) {
  msg::BvcActivation m;
  m.header(MakeHeader(a.frame_seq, a.t_ns, source));
  m.stored(a.stored);
  m.matched(a.matched);
  m.match_frame_seq(a.match_frame_seq);
  m.x(a.pose.x);
  m.y(a.pose.y);
  m.yaw(a.pose.yaw);
  m.dz(a.dz);
  m.tried(a.tried);
  m.fitness(a.fitness);
  m.rms_m(a.rms_m);
  m.margin(a.margin);
  m.key_distance(a.key_distance);
  m.similarity(a.similarity);
  m.n_points(a.n_points);
  m.n_directions(static_cast<std::uint32_t>(a.n_directions));
  m.n_distances(static_cast<std::uint32_t>(a.n_distances));
  m.code(a.code);
  m.along_yaw(a.along_yaw);
  m.sigma_along_m(a.sigma_along_m);
  m.sigma_across_m(a.sigma_across_m);
  return m;
}

std::string FromMsg(const msg::BvcActivation& m, bvc::BvcActivation* a) {
  if (!m.code().empty() &&
      m.code().size() != static_cast<std::size_t>(m.n_directions()) * m.n_distances()) {
    return "BvcActivation code size does not match n_directions x n_distances";
  }
  if (std::isnan(m.along_yaw()) || std::isnan(m.sigma_along_m()) ||
      std::isnan(m.sigma_across_m())) {
    return "BvcActivation: NaN uncertainty";
  }
  a->frame_seq = m.header().frame_seq();
  a->t_ns = m.header().stamp_ns();
  a->stored = m.stored();
  a->matched = m.matched();
  a->match_frame_seq = m.match_frame_seq();
  a->pose = {m.x(), m.y(), m.yaw()};
  a->dz = m.dz();
  a->tried = m.tried();
  a->fitness = m.fitness();
  a->rms_m = m.rms_m();
  a->margin = m.margin();
  a->key_distance = m.key_distance();
  a->similarity = m.similarity();
  a->n_points = m.n_points();
  a->n_directions = static_cast<int>(m.n_directions());
  a->n_distances = static_cast<int>(m.n_distances());
  a->code = m.code();
  a->along_yaw = m.along_yaw();
  a->sigma_along_m = m.sigma_along_m();
  a->sigma_across_m = m.sigma_across_m();
  return "";
}

msg::HdState ToMsg(const HdState& s, const std::string& source) {
  msg::HdState m;
  m.header(MakeHeader(s.frame_seq, s.t_ns, source));
  m.heading(s.heading);
  m.omega(s.omega);
  m.n_theta(s.n_theta);
  m.n_nu(s.n_nu);
  m.activity(s.activity);
  m.calibrated(s.calibrated);
  return m;
}

std::string FromMsg(const msg::HdState& m, HdState* s) {
  if (m.activity().size() != static_cast<std::size_t>(m.n_theta()) * m.n_nu()) {
    return "HdState: activity size does not match its shape";
  }
  if (!std::isfinite(m.heading()) || !std::isfinite(m.omega()) || !AllFinite(m.activity())) {
    return "HdState: non-finite values";
  }
  s->frame_seq = m.header().frame_seq();
  s->t_ns = m.header().stamp_ns();
  s->heading = m.heading();
  s->omega = m.omega();
  s->n_theta = static_cast<int>(m.n_theta());
  s->n_nu = static_cast<int>(m.n_nu());
  s->activity = m.activity();
  s->calibrated = m.calibrated();
  return "";
}

msg::GridState ToMsg(const GridState& s, const std::string& source) {
  msg::GridState m;
  m.header(MakeHeader(s.frame_seq, s.t_ns, source));
  m.grid_module(static_cast<uint32_t>(s.module));
  m.phase_x(s.phase_x);
  m.phase_y(s.phase_y);
  m.n_theta(s.n_theta);
  m.n_nu(s.n_nu);
  m.sheet(s.sheet);
  m.activity(s.activity);
  m.calibrated(s.calibrated);
  return m;
}

std::string FromMsg(const msg::GridState& m, GridState* s) {
  const std::size_t nt = m.n_theta(), nn = m.n_nu();
  if (m.sheet().size() != nt * nt) return "GridState: sheet size does not match its shape";
  if (!m.activity().empty() && m.activity().size() != nt * nt * nn * nn) {
    return "GridState: activity size does not match its shape";
  }
  if (m.grid_module() > 15) return "GridState: bad module index";
  if (!AllFinite(m.sheet())) return "GridState: non-finite values";
  s->frame_seq = m.header().frame_seq();
  s->t_ns = m.header().stamp_ns();
  s->module = static_cast<int>(m.grid_module());
  s->phase_x = m.phase_x();
  s->phase_y = m.phase_y();
  s->n_theta = static_cast<int>(nt);
  s->n_nu = static_cast<int>(nn);
  s->sheet = m.sheet();
  s->activity = m.activity();
  s->calibrated = m.calibrated();
  return "";
}

msg::PlaceCode ToMsg(const PlaceCode& c, const std::string& impl, const std::string& source) {
  msg::PlaceCode m;
  m.header(MakeHeader(c.frame_seq, c.t_ns, source));
  m.ids(c.ids);
  m.rates(c.rates);
  m.sparsity(c.sparsity);
  m.mean(c.mean);
  m.n_cells(c.n_cells);
  m.impl(impl);
  return m;
}

std::string FromMsg(const msg::PlaceCode& m, PlaceCode* c) {
  if (m.ids().size() != m.rates().size()) return "PlaceCode: ids and rates differ in length";
  if (!AllFinite(m.rates())) return "PlaceCode: non-finite rates";
  for (std::size_t i = 0; i < m.ids().size(); ++i) {
    if (m.ids()[i] >= m.n_cells() || (i && m.ids()[i] <= m.ids()[i - 1])) {
      return "PlaceCode: ids must be ascending and below n_cells";
    }
  }
  c->frame_seq = m.header().frame_seq();
  c->t_ns = m.header().stamp_ns();
  c->ids = m.ids();
  c->rates = m.rates();
  c->sparsity = m.sparsity();
  c->mean = m.mean();
  c->n_cells = m.n_cells();
  return "";
}

}  // namespace cogmap::services
