// Transport latency between two processes for stereo frames (default 1241 x 376 grey pairs)
// at a given rate: the publisher stamps each frame with CLOCK_MONOTONIC, a forked subscriber
// measures arrival minus stamp and prints p50/p99. Usage: bench_transport --rate 100 --frames 500
#include <sys/wait.h>
#include <unistd.h>

#include <cogmap/services/convert.h>
#include <cogmap/transport/node.h>
#include <time.h>
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>

using namespace cogmap;

namespace {
std::int64_t NowNs() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

int Subscriber(int domain, int frames, double timeout_s) {
  transport::Node node(domain, "bench_sub");
  auto* reader = node.CreateReader<msg::StereoFrame>();
  std::vector<double> ms;
  msg::StereoFrame f;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(long(timeout_s));
  while (static_cast<int>(ms.size()) < frames && std::chrono::steady_clock::now() < deadline) {
    if (!reader->Take(&f, std::chrono::milliseconds(100))) continue;
    ms.push_back((NowNs() - f.header().stamp_ns()) / 1e6);
  }
  std::sort(ms.begin(), ms.end());
  if (ms.empty()) {
    std::printf("received 0 frames\n");
    std::fflush(stdout);
    return 1;
  }
  auto pct = [&](double p) { return ms[static_cast<std::size_t>(p * (ms.size() - 1))]; };
  std::printf("received %zu/%d frames  latency p50 %.3f ms  p99 %.3f ms  max %.3f ms\n", ms.size(),
              frames, pct(0.5), pct(0.99), ms.back());
  std::fflush(stdout);
  return static_cast<int>(ms.size()) == frames ? 0 : 1;
}
}  // namespace

int main(int argc, char** argv) {
  double rate = 10;
  int frames = 200, width = 1241, height = 376, domain = 50;
  CLI::App app{"bench_transport: StereoFrame latency between two processes"};
  app.add_option("--rate", rate, "frames per second");
  app.add_option("--frames", frames, "frames to send (after 20 warm-up frames)");
  app.add_option("--width", width);
  app.add_option("--height", height);
  app.add_option("--domain", domain);
  CLI11_PARSE(app, argc, argv);
  const pid_t child = fork();
  if (child == 0) _exit(Subscriber(domain, frames, frames / rate + 30));
  transport::Node node(domain, "bench_pub");
  auto writer = node.CreateWriter<msg::StereoFrame>();
  writer.WaitForMatched(1, std::chrono::seconds(20));
  io::StereoPair pair;
  pair.left = cv::Mat(height, width, CV_8UC1);
  pair.right = cv::Mat(height, width, CV_8UC1);
  cv::randu(pair.left, 0, 255);
  cv::randu(pair.right, 0, 255);
  msg::StereoFrame m = services::ToMsg(pair, io::StereoCalib{}, "bench_pub");
  const auto period = std::chrono::nanoseconds(static_cast<long>(1e9 / rate));
  auto next = std::chrono::steady_clock::now();
  for (int k = 0; k < frames; ++k) {
    std::this_thread::sleep_until(next);
    next += period;
    m.header().frame_seq(k);
    m.header().stamp_ns(NowNs());
    writer.Write(m);
  }
  int status = 0;
  waitpid(child, &status, 0);
  std::printf("rate %.0f Hz, %dx%d stereo pair (%.2f MB)\n", rate, width, height,
              2.0 * width * height / 1e6);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1;
}
