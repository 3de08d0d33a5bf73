#include "heading.h"

#include <stdexcept>

namespace cogmap::example {

void ReadOptions(config::Reader& r, HeadingOptions* o) {
  r.Get("gain", &o->gain, -10.0, 10.0);
  r.Get("initial", &o->initial);
}

HeadingIntegrator::HeadingIntegrator(const HeadingOptions& options)
    : options_(options), heading_(options.initial) {
  if (options_.gain == 0.0) throw std::invalid_argument("example.gain must not be 0");
}

HdState HeadingIntegrator::Step(const Odometry& odo) {
  heading_ += options_.gain * odo.omega * odo.dt;
  HdState s;
  s.frame_seq = odo.frame_seq;
  s.t_ns = odo.t_ns;
  s.heading = heading_;
  s.omega = odo.omega;
  return s;
}

std::string HeadingIntegrator::SerializeState() const { return std::to_string(heading_); }

void HeadingIntegrator::DeserializeState(const std::string& bytes) { heading_ = std::stod(bytes); }

}  // namespace cogmap::example
