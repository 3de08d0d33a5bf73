// What a 30 MB dentate gyrus checkpoint costs the region every checkpoint_every frames, and what
// the two replaced steps cost in the same run: zlib's CRC-32 of the container (now libdeflate's,
// the same values) and the DG's own FNV-1a 64 over its weights (a libdeflate CRC-32 since DG
// state version 2).
#include <benchmark/benchmark.h>
#include <cogmap/state/container.h>
#include <libdeflate.h>
#include <zlib.h>

#include <cstdint>
#include <filesystem>
#include <string>

namespace {

constexpr std::size_t kDgStateBytes = 6400u * 1200u * 4u;  // M x N float32 weights

const std::string& DgSizedBytes() {
  static const std::string bytes = [] {
    std::string b(kDgStateBytes, '\0');
    std::uint32_t x = 12345;
    for (char& c : b) {
      x = x * 1664525u + 1013904223u;
      c = static_cast<char>(x >> 24);
    }
    return b;
  }();
  return bytes;
}

void BM_Crc32(benchmark::State& state) {
  const std::string& b = DgSizedBytes();
  const bool zlib = state.range(0) == 0;
  for (auto _ : state) {
    const std::uint32_t crc = zlib ? static_cast<std::uint32_t>(crc32_z(
                                         0, reinterpret_cast<const Bytef*>(b.data()), b.size()))
                                   : libdeflate_crc32(0, b.data(), b.size());
    benchmark::DoNotOptimize(crc);
  }
  state.SetLabel(zlib ? "zlib (before)" : "libdeflate (now)");
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * b.size()));
}
BENCHMARK(BM_Crc32)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_Fnv1a64(benchmark::State& state) {
  const std::string& b = DgSizedBytes();
  for (auto _ : state) {
    std::uint64_t h = 1469598103934665603ull;
    for (unsigned char c : b) {
      h ^= c;
      h *= 1099511628211ull;
    }
    benchmark::DoNotOptimize(h);
  }
  state.SetLabel("DG state version 1's checksum (before)");
}
BENCHMARK(BM_Fnv1a64)->Unit(benchmark::kMillisecond);

void BM_EncodeAndSave(benchmark::State& state) {
  cogmap::state::Container c("bench");
  c.Put("dg", DgSizedBytes());
  c.PutU64("last_frame", 49);
  const std::string path =
      (std::filesystem::temp_directory_path() / "cogmap_state_bench.ckpt").string();
  for (auto _ : state) cogmap::state::Save(path, c);
  std::filesystem::remove(path);
  state.SetLabel("container of a 30 MB part, written to the temp directory");
}
BENCHMARK(BM_EncodeAndSave)->Unit(benchmark::kMillisecond);

}  // namespace
