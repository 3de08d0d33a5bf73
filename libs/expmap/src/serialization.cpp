#include <cmath>
#include <stdexcept>
#include <string>

#include "cogmap/expmap/experience_map.h"
#include "proto/expmap.pb.h"

namespace cogmap::expmap {
namespace {

constexpr std::uint32_t kFormatVersion = 1;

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
  }
  for (const Link& l : links_) {
    pb::Link* pl = m.add_links();
    pl->set_from(l.from);
    pl->set_to(l.to);
    ToPb(l.delta, pl->mutable_delta());
    pl->set_loop(l.loop);
    pl->set_frame_seq(l.frame_seq);
  }
  pb::FrameRecords* fr = m.mutable_frames();
  for (const FrameRecord& f : frames_) {
    fr->add_frame_seq(f.frame_seq);
    fr->add_vertex(f.vertex);
    fr->add_dx(f.offset.x);
    fr->add_dy(f.offset.y);
    fr->add_dyaw(f.offset.yaw);
  }
  for (const LoopEvent& e : loops_) {
    pb::LoopEvent* pe = m.add_loops();
    pe->set_frame(e.frame);
    pe->set_matched_frame(e.matched_frame);
    pe->set_vertex(e.vertex);
    pe->set_matched_vertex(e.matched_vertex);
    pe->set_overlap(e.overlap);
  }
  m.set_has_current(current_ != kNoVertex);
  m.set_current_vertex(current_ == kNoVertex ? 0 : current_);
  ToPb(offset_, m.mutable_offset());
  for (const auto& [view, vertex] : view_home_) {
    m.add_view_home_view(view);
    m.add_view_home_vertex(vertex);
  }
  std::string out;
  m.SerializeToString(&out);
  return out;
}

void ExperienceMap::DeserializeState(const std::string& bytes) {
  pb::ExperienceMap m;
  if (!m.ParseFromString(bytes)) Corrupt("not a valid protobuf message");
  if (m.format_version() != kFormatVersion) {
    Corrupt("format version " + std::to_string(m.format_version()) + ", expected " +
            std::to_string(kFormatVersion));
  }
  // Build into a fresh map; *this is replaced only when everything checked out.
  ExperienceMap fresh(options_);
  const auto n = static_cast<std::uint32_t>(m.vertices_size());
  for (std::uint32_t i = 0; i < n; ++i) {
    const pb::Vertex& pv = m.vertices(static_cast<int>(i));
    if (pv.id() != i) Corrupt("vertex " + std::to_string(i) + " has id " + std::to_string(pv.id()));
    Vertex v;
    v.id = i;
    v.pose = FromPb(pv.pose(), "vertex " + std::to_string(i));
    v.code.assign(pv.code().begin(), pv.code().end());
    for (std::size_t k = 1; k < v.code.size(); ++k) {
      if (v.code[k] <= v.code[k - 1])
        Corrupt("vertex " + std::to_string(i) + " code not ascending");
    }
    v.view_id = pv.view_id();
    v.view_valid = pv.view_valid();
    v.frame_seq = pv.frame_seq();
    v.t_ns = pv.t_ns();
    fresh.vertices_.push_back(std::move(v));
  }
  for (int i = 0; i < m.links_size(); ++i) {
    const pb::Link& pl = m.links(i);
    if (pl.from() >= n || pl.to() >= n)
      Corrupt("link " + std::to_string(i) + " names a missing vertex");
    fresh.links_.push_back({pl.from(), pl.to(), FromPb(pl.delta(), "link " + std::to_string(i)),
                            pl.loop(), pl.frame_seq()});
  }
  const pb::FrameRecords& fr = m.frames();
  const int nf = fr.frame_seq_size();
  if (fr.vertex_size() != nf || fr.dx_size() != nf || fr.dy_size() != nf || fr.dyaw_size() != nf) {
    Corrupt("per-frame arrays have different lengths");
  }
  for (int i = 0; i < nf; ++i) {
    if (fr.vertex(i) >= n) Corrupt("frame record " + std::to_string(i) + " names a missing vertex");
    const Pose2 off{fr.dx(i), fr.dy(i), fr.dyaw(i)};
    if (!std::isfinite(off.x) || !std::isfinite(off.y) || !std::isfinite(off.yaw)) {
      Corrupt("non-finite offset in frame record " + std::to_string(i));
    }
    fresh.frames_.push_back({fr.frame_seq(i), fr.vertex(i), off});
  }
  for (int i = 0; i < m.loops_size(); ++i) {
    const pb::LoopEvent& pe = m.loops(i);
    if (pe.vertex() >= n || pe.matched_vertex() >= n) {
      Corrupt("loop event " + std::to_string(i) + " names a missing vertex");
    }
    fresh.loops_.push_back(
        {pe.frame(), pe.matched_frame(), pe.vertex(), pe.matched_vertex(), pe.overlap()});
  }
  if (m.has_current()) {
    if (m.current_vertex() >= n) Corrupt("current vertex is missing");
    fresh.current_ = m.current_vertex();
  }
  fresh.offset_ = FromPb(m.offset(), "offset");
  if (m.view_home_view_size() != m.view_home_vertex_size()) Corrupt("view homes are unpaired");
  for (int i = 0; i < m.view_home_view_size(); ++i) {
    if (m.view_home_vertex(i) >= n) Corrupt("view home names a missing vertex");
    fresh.view_home_[m.view_home_view(i)] = m.view_home_vertex(i);
  }
  fresh.RebuildIndex();
  *this = std::move(fresh);
}

}  // namespace cogmap::expmap
