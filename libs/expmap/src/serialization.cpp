#include <cmath>
#include <stdexcept>
#include <string>

#include "cogmap/expmap/experience_map.h"
#include "proto/expmap.pb.h"

namespace cogmap::expmap {
namespace {

// 2: heights, link standard deviations, per-frame tilt, metric view homes. 1 is still read.
constexpr std::uint32_t kFormatVersion = 2;

void ToPb(const Pose2& p, pb::Pose2* out) {
  out->set_x(p.x);
  out->set_y(p.y);
  out->set_yaw(p.yaw);
}

Pose2 FromPb(const pb::Pose2& p, const std::string& what) {
  if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.yaw())) {
    throw std::runtime_error("experience map state: non-finite pose in " + what);
  }
  return {p.x(), p.y(), p.yaw()};
}

void ToPb(const Eigen::Quaterniond& q, pb::Quaternion* out) {
  out->set_w(q.w());
  out->set_x(q.x());
  out->set_y(q.y());
  out->set_z(q.z());
}

Eigen::Quaterniond FromPb(const pb::Quaternion& q, const std::string& what) {
  const Eigen::Quaterniond out(q.w(), q.x(), q.y(), q.z());
  if (!out.coeffs().allFinite() || std::fabs(out.norm() - 1.0) > 1e-6) {
    throw std::runtime_error("experience map state: bad rotation in " + what);
  }
  return out;
}

[[noreturn]] void Corrupt(const std::string& why) {
  throw std::runtime_error("experience map state is corrupt: " + why);
}

}  // namespace

std::string ExperienceMap::SerializeState() const {
  pb::ExperienceMap m;
  m.set_format_version(kFormatVersion);
  for (const Vertex& v : vertices_) {
    pb::Vertex* pv = m.add_vertices();
    pv->set_id(v.id);
    ToPb(v.pose, pv->mutable_pose());
    for (const std::uint32_t u : v.code) pv->add_code(u);
    pv->set_view_id(v.view_id);
    pv->set_view_valid(v.view_valid);
    pv->set_frame_seq(v.frame_seq);
    pv->set_t_ns(v.t_ns);
    pv->set_z(v.z);
  }
  for (const Link& l : links_) {
    pb::Link* pl = m.add_links();
    pl->set_from(l.from);
    pl->set_to(l.to);
    ToPb(l.delta, pl->mutable_delta());
    pl->set_loop(l.loop);
    pl->set_frame_seq(l.frame_seq);
    pl->set_dz(l.dz);
    pl->set_sigma_xy(l.sigma_xy);
    pl->set_sigma_yaw(l.sigma_yaw);
  }
  pb::FrameRecords* fr = m.mutable_frames();
  for (const FrameRecord& f : frames_) {
    fr->add_frame_seq(f.frame_seq);
    fr->add_vertex(f.vertex);
    fr->add_dx(f.offset.x);
    fr->add_dy(f.offset.y);
    fr->add_dyaw(f.offset.yaw);
    fr->add_dz(f.dz);
    fr->add_tilt_w(f.tilt.w());
    fr->add_tilt_x(f.tilt.x());
    fr->add_tilt_y(f.tilt.y());
    fr->add_tilt_z(f.tilt.z());
    fr->add_step_x(f.step.x);
    fr->add_step_y(f.step.y);
    fr->add_step_yaw(f.step.yaw);
    fr->add_step_dz(f.step_dz);
  }
  for (const LoopEvent& e : loops_) {
    pb::LoopEvent* pe = m.add_loops();
    pe->set_frame(e.frame);
    pe->set_matched_frame(e.matched_frame);
    pe->set_vertex(e.vertex);
    pe->set_matched_vertex(e.matched_vertex);
    pe->set_overlap(e.overlap);
    pe->set_vertex_frame(e.vertex_frame);
    pe->set_view_frame(e.view_frame);
    ToPb(e.link, pe->mutable_link());
    pe->set_link_dz(e.link_dz);
    pe->set_inliers(e.inliers);
    pe->set_source(static_cast<std::uint32_t>(e.source));
  }
  m.set_has_current(current_ != kNoVertex);
  m.set_current_vertex(current_ == kNoVertex ? 0 : current_);
  ToPb(offset_, m.mutable_offset());
  for (const auto& [view, home] : view_home_) {
    pb::ViewHome* ph = m.add_view_homes();
    ph->set_view(view);
    ph->set_vertex(home.vertex);
    ToPb(home.offset, ph->mutable_offset());
    ph->set_dz(home.dz);
    ToPb(home.tilt, ph->mutable_tilt());
  }
  m.set_offset_dz(offset_dz_);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) m.add_t_w_c(T_w_c_.matrix()(r, c));
  }
  m.set_has_streak(streak_vertex_ != kNoVertex);
  m.set_streak_vertex(streak_vertex_ == kNoVertex ? 0 : streak_vertex_);
  m.set_streak(streak_);
  m.set_boundary_streak(boundary_streak_);
  ToPb(boundary_correction_, m.mutable_boundary_correction());
  m.set_loaded_map(loaded_map_);
  std::string out;
  m.SerializeToString(&out);
  return out;
}

namespace {

// Format 1 had no link standard deviations: the current options' ones.
void FillLegacySigmas(const ExpMapOptions& o, Link* l) {
  if (l->sigma_xy > 0 && l->sigma_yaw > 0) return;
  const double length = std::hypot(l->delta.x, l->delta.y);
  l->sigma_xy =
      l->loop ? o.loop_sigma_xy_min : o.odom_sigma_xy_min + o.odom_sigma_xy_per_m * length;
  l->sigma_yaw =
      l->loop ? o.loop_sigma_yaw_min : o.odom_sigma_yaw_min + o.odom_sigma_yaw_per_m * length;
}

}  // namespace

void ExperienceMap::DeserializeState(const std::string& bytes) {
  pb::ExperienceMap m;
  if (!m.ParseFromString(bytes)) Corrupt("not a valid protobuf message");
  if (m.format_version() != kFormatVersion && m.format_version() != 1) {
    Corrupt("format version " + std::to_string(m.format_version()) + ", expected " +
            std::to_string(kFormatVersion));
  }
  // Build into a fresh map; *this is replaced only when everything checked out.
  ExperienceMap fresh(options_);
  fresh.ReadGraph(m);
  fresh.ReadFrames(m);
  const auto n = static_cast<std::uint32_t>(fresh.vertices_.size());
  if (m.has_current()) {
    if (m.current_vertex() >= n) Corrupt("current vertex is missing");
    fresh.current_ = m.current_vertex();
  }
  fresh.offset_ = FromPb(m.offset(), "offset");
  fresh.offset_dz_ = m.offset_dz();
  if (m.t_w_c_size() == 12) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) fresh.T_w_c_.matrix()(r, c) = m.t_w_c(4 * r + c);
    }
  } else if (m.t_w_c_size() != 0) {
    Corrupt("VO pose has " + std::to_string(m.t_w_c_size()) + " values");
  }
  if (!fresh.T_w_c_.matrix().allFinite() || !std::isfinite(fresh.offset_dz_)) {
    Corrupt("non-finite VO pose or height");
  }
  if (m.has_streak()) {
    if (m.streak_vertex() >= n) Corrupt("streak vertex is missing");
    fresh.streak_vertex_ = m.streak_vertex();
    fresh.streak_ = m.streak();
  }
  fresh.boundary_streak_ = m.boundary_streak();
  fresh.loaded_map_ = m.loaded_map();
  if (m.has_boundary_correction()) {
    fresh.boundary_correction_ = FromPb(m.boundary_correction(), "boundary correction");
  }
  fresh.ReadViewHomes(m);
  fresh.RebuildLinkIndex();
  *this = std::move(fresh);
}

void ExperienceMap::ReadGraph(const pb::ExperienceMap& m) {
  const auto n = static_cast<std::uint32_t>(m.vertices_size());
  for (std::uint32_t i = 0; i < n; ++i) {
    const pb::Vertex& pv = m.vertices(static_cast<int>(i));
    if (pv.id() != i) Corrupt("vertex " + std::to_string(i) + " has id " + std::to_string(pv.id()));
    Vertex v;
    v.id = i;
    v.pose = FromPb(pv.pose(), "vertex " + std::to_string(i));
    v.z = pv.z();
    if (!std::isfinite(v.z)) Corrupt("non-finite height of vertex " + std::to_string(i));
    v.code.assign(pv.code().begin(), pv.code().end());
    for (std::size_t k = 1; k < v.code.size(); ++k) {
      if (v.code[k] <= v.code[k - 1])
        Corrupt("vertex " + std::to_string(i) + " code not ascending");
    }
    v.view_id = pv.view_id();
    v.view_valid = pv.view_valid();
    v.frame_seq = pv.frame_seq();
    v.t_ns = pv.t_ns();
    vertices_.push_back(std::move(v));
  }
  for (int i = 0; i < m.links_size(); ++i) {
    const pb::Link& pl = m.links(i);
    const std::string what = "link " + std::to_string(i);
    if (pl.from() >= n || pl.to() >= n) Corrupt(what + " names a missing vertex");
    Link l{pl.from(),     pl.to(),        FromPb(pl.delta(), what),
           pl.loop(),     pl.frame_seq(), pl.dz(),
           pl.sigma_xy(), pl.sigma_yaw()};
    if (m.format_version() == 1) FillLegacySigmas(options_, &l);
    if (!std::isfinite(l.dz) || !(l.sigma_xy > 0) || !(l.sigma_yaw > 0) ||
        !std::isfinite(l.sigma_xy) || !std::isfinite(l.sigma_yaw)) {
      Corrupt(what + " has a bad height or standard deviation");
    }
    links_.push_back(l);
  }
  for (int i = 0; i < m.loops_size(); ++i) {
    const pb::LoopEvent& pe = m.loops(i);
    if (pe.vertex() >= n || pe.matched_vertex() >= n) {
      Corrupt("loop event " + std::to_string(i) + " names a missing vertex");
    }
    LoopEvent e{pe.frame(), pe.matched_frame(), pe.vertex(), pe.matched_vertex(), pe.overlap()};
    e.vertex_frame = pe.vertex_frame();
    e.view_frame = pe.view_frame();
    e.link = FromPb(pe.link(), "loop event " + std::to_string(i));
    e.link_dz = pe.link_dz();
    e.inliers = pe.inliers();
    if (pe.source() > static_cast<std::uint32_t>(LoopSource::kBoundary)) {
      Corrupt("loop event " + std::to_string(i) + " has an unknown source");
    }
    e.source = static_cast<LoopSource>(pe.source());
    loops_.push_back(e);
  }
}

void ExperienceMap::ReadFrames(const pb::ExperienceMap& m) {
  const auto n = static_cast<std::uint32_t>(vertices_.size());
  const pb::FrameRecords& fr = m.frames();
  const int nf = fr.frame_seq_size();
  if (fr.vertex_size() != nf || fr.dx_size() != nf || fr.dy_size() != nf || fr.dyaw_size() != nf) {
    Corrupt("per-frame arrays have different lengths");
  }
  const bool v2 = m.format_version() >= 2;
  if (v2 && (fr.dz_size() != nf || fr.tilt_w_size() != nf || fr.tilt_x_size() != nf ||
             fr.tilt_y_size() != nf || fr.tilt_z_size() != nf)) {
    Corrupt("per-frame height and tilt arrays have different lengths");
  }
  const bool steps = fr.step_x_size() == nf;  // absent before frame smoothing
  if ((steps || fr.step_x_size() != 0) &&
      (!steps || fr.step_y_size() != nf || fr.step_yaw_size() != nf || fr.step_dz_size() != nf)) {
    Corrupt("per-frame step arrays have different lengths");
  }
  for (int i = 0; i < nf; ++i) {
    const std::string what = "frame record " + std::to_string(i);
    if (fr.vertex(i) >= n) Corrupt(what + " names a missing vertex");
    FrameRecord f;
    f.frame_seq = fr.frame_seq(i);
    f.vertex = fr.vertex(i);
    f.offset = {fr.dx(i), fr.dy(i), fr.dyaw(i)};
    if (!std::isfinite(f.offset.x) || !std::isfinite(f.offset.y) || !std::isfinite(f.offset.yaw)) {
      Corrupt("non-finite offset in " + what);
    }
    if (v2) {
      f.dz = fr.dz(i);
      pb::Quaternion q;
      q.set_w(fr.tilt_w(i));
      q.set_x(fr.tilt_x(i));
      q.set_y(fr.tilt_y(i));
      q.set_z(fr.tilt_z(i));
      f.tilt = FromPb(q, what);
      if (!std::isfinite(f.dz)) Corrupt("non-finite height in " + what);
    }
    if (steps) {
      f.step = {fr.step_x(i), fr.step_y(i), fr.step_yaw(i)};
      f.step_dz = fr.step_dz(i);
      if (!std::isfinite(f.step.x) || !std::isfinite(f.step.y) || !std::isfinite(f.step.yaw) ||
          !std::isfinite(f.step_dz)) {
        Corrupt("non-finite step in " + what);
      }
    } else if (!frames_.empty() && frames_.back().vertex == f.vertex) {
      f.step = Between(frames_.back().offset, f.offset);  // older state: the step within a vertex
      f.step_dz = f.dz - frames_.back().dz;
    }
    frames_.push_back(f);
  }
}

void ExperienceMap::ReadViewHomes(const pb::ExperienceMap& m) {
  const auto n = static_cast<std::uint32_t>(vertices_.size());
  if (m.view_home_view_size() != m.view_home_vertex_size()) Corrupt("view homes are unpaired");
  for (int i = 0; i < m.view_home_view_size(); ++i) {  // format 1: offsets unknown
    if (m.view_home_vertex(i) >= n) Corrupt("view home names a missing vertex");
    view_home_[m.view_home_view(i)].vertex = m.view_home_vertex(i);
  }
  for (const pb::ViewHome& h : m.view_homes()) {
    const std::string what = "view home " + std::to_string(h.view());
    if (h.vertex() >= n) Corrupt(what + " names a missing vertex");
    if (!std::isfinite(h.dz())) Corrupt("non-finite height in " + what);
    view_home_[h.view()] = {h.vertex(), FromPb(h.offset(), what), h.dz(),
                            h.has_tilt() ? FromPb(h.tilt(), what) : Eigen::Quaterniond::Identity()};
  }
}

}  // namespace cogmap::expmap
