#include "slmsim/io/checkpoint.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>

#include "slmsim/core/binary.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/core/parallel.hpp"
#include "slmsim/io/output.hpp"

namespace slmsim::io {

namespace fs = std::filesystem;

namespace {
constexpr char kMagic[8] = {'S', 'L', 'M', 'S', 'I', 'M', 'C', 'K'};

std::int64_t step_of(const fs::path& p) {
  const std::string name = p.filename().string();  // checkpoint_<step>.bin
  if (name.rfind("checkpoint_", 0) != 0 || p.extension() != ".bin") return -1;
  const std::string digits = name.substr(11, name.size() - 11 - 4);
  if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 18)
    return -1;
  return std::stoll(digits);
}
}  // namespace

fs::path write_checkpoint(const fs::path& dir, std::int64_t step, const std::string& payload) {
  BinaryWriter w;
  w.put(kMagic);
  w.put<std::uint32_t>(checkpoint_format_version);
  w.put<std::uint64_t>(payload.size());
  std::string bytes = w.bytes() + payload;
  BinaryWriter tail;
  tail.put<std::uint64_t>(fnv1a64(payload.data(), payload.size()));
  bytes += tail.bytes();
  fs::path file = dir / fmt::format("checkpoint_{:012d}.bin", step);
  if (!parallel::writes_files()) return file;  // MPI: rank 0 writes the checkpoint
  // Test hook: when an earlier checkpoint exists, pause in the middle of writing this one so a
  // test can kill the process there (the earlier one must then be used by resume).
  const char* delay = std::getenv("SLMSIM_TEST_CHECKPOINT_PAUSE");
  if (delay && !list_checkpoints(dir).empty()) {
    std::ofstream partial(file.string() + ".tmp", std::ios::binary);
    partial.write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
    partial.flush();
    std::this_thread::sleep_for(std::chrono::duration<double>(std::atof(delay)));
  }
  write_file_atomic(file, bytes);
  auto all = list_checkpoints(dir);
  for (std::size_t k = 2; k < all.size(); ++k) {
    std::error_code ec;
    fs::remove(all[k], ec);
  }
  return file;
}

std::string read_checkpoint(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open the checkpoint", file.string()));
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  BinaryReader r(bytes.data(), bytes.size(), file.string());
  char magic[8];
  for (char& c : magic) c = r.get<char>();
  if (std::string(magic, 8) != std::string(kMagic, 8))
    throw Error(fmt::format("{}: not a slmsim checkpoint", file.string()));
  const auto version = r.get<std::uint32_t>();
  if (version != checkpoint_format_version)
    throw Error(fmt::format("{}: checkpoint format version {} (this slmsim reads version {})", file.string(),
                            version, checkpoint_format_version));
  const auto size = r.get<std::uint64_t>();
  const std::size_t header = 8 + 4 + 8;
  if (size > bytes.size() || bytes.size() != header + size + 8)
    throw Error(fmt::format("{}: truncated checkpoint ({} bytes, expected {})", file.string(), bytes.size(),
                            header + size + 8));
  std::string payload = bytes.substr(header, size);
  BinaryReader t(bytes.data() + header + size, 8, file.string());
  if (t.get<std::uint64_t>() != fnv1a64(payload.data(), payload.size()))
    throw Error(fmt::format("{}: checksum mismatch (corrupt checkpoint)", file.string()));
  return payload;
}

std::vector<fs::path> list_checkpoints(const fs::path& dir) {
  std::vector<std::pair<std::int64_t, fs::path>> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::int64_t s = step_of(e.path());
    if (s >= 0 && e.is_regular_file()) found.emplace_back(s, e.path());
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<fs::path> out;
  out.reserve(found.size());
  for (auto& f : found) out.push_back(std::move(f.second));
  return out;
}

}  // namespace slmsim::io
