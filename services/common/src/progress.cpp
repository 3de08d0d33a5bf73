#include "cogmap/services/progress.h"

#include <unistd.h>

#include <cstdio>

namespace cogmap::services {

ProgressBar::ProgressBar(std::string label, std::uint64_t total, bool force)
    : label_(std::move(label)),
      total_(total),
      enabled_(force || isatty(STDERR_FILENO)),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

void ProgressBar::Update(std::uint64_t done, const std::string& extra) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (done < total_ && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  const double secs = std::chrono::duration<double>(now - start_).count();
  const double rate = secs > 0 ? done / secs : 0.0;
  const double eta = rate > 0 ? (total_ - done) / rate : 0.0;
  const int width = 30;
  const int filled = total_ ? static_cast<int>(width * done / total_) : width;
  std::string bar(filled, '#');
  bar.resize(width, '.');
  std::fprintf(stderr, "\r%s [%s] %llu/%llu %.1f fps ETA %.0fs %s   ", label_.c_str(), bar.c_str(),
               static_cast<unsigned long long>(done), static_cast<unsigned long long>(total_), rate,
               eta, extra.c_str());
  std::fflush(stderr);
}

void ProgressBar::Finish(const std::string& extra) {
  if (!enabled_) return;
  Update(total_, extra);
  std::fprintf(stderr, "\n");
}

}  // namespace cogmap::services
