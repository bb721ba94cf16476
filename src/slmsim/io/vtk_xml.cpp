#include "slmsim/io/vtk_xml.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <zlib.h>

#include <algorithm>
#include <cstring>

#include "slmsim/core/enum_names.hpp"
#include "slmsim/core/error.hpp"

namespace slmsim::io {

namespace {

constexpr std::size_t kBlockBytes = 32768;  // VTK's default compression block
constexpr int kBlocksPerThread = 4;         // blocks compressed per thread and batch
constexpr int kZlibLevel = 1;               // Z_BEST_SPEED: see bench/bench_io_vtk.cpp
constexpr std::size_t kAsciiFlush = std::size_t{1} << 20;
// The offset attribute's value is only known once the arrays before it are compressed: 21 bytes are
// kept for it and patched to `DIGITS"` plus spaces (readers such as meshio want plain digits).
constexpr const char* kOffsetPlaceholder = "0\"                   ";

const char* type_name(VtkType t) { return enum_name(t, std::array{"Float64", "Int64", "UInt8"}, "Float64"); }

std::size_t type_size(VtkType t) { return t == VtkType::UInt8 ? 1 : 8; }

std::string open_tag(const VtkArray& a, const char* format) {
  std::string s = fmt::format("<DataArray type=\"{}\"", type_name(a.type));
  if (!a.name.empty()) s += fmt::format(" Name=\"{}\"", a.name);
  if (a.components > 0) s += fmt::format(" NumberOfComponents=\"{}\"", a.components);
  s += fmt::format(" format=\"{}\"", format);
  return s;
}

// Fills `out` with values [first, first + count) of `a` in its binary type (little-endian host).
void fill_block(const VtkArray& a, std::size_t first, std::size_t count, unsigned char* out) {
  switch (a.type) {
    case VtkType::Float64:
      for (std::size_t j = 0; j < count; ++j) {
        const double v = a.get(first + j);
        std::memcpy(out + 8 * j, &v, 8);
      }
      break;
    case VtkType::Int64:
      for (std::size_t j = 0; j < count; ++j) {
        const auto v = static_cast<std::int64_t>(a.get(first + j));
        std::memcpy(out + 8 * j, &v, 8);
      }
      break;
    case VtkType::UInt8:
      for (std::size_t j = 0; j < count; ++j) out[j] = static_cast<unsigned char>(a.get(first + j));
      break;
  }
}

}  // namespace

VtkXmlWriter::VtkXmlWriter(std::filesystem::path path, VtkFormat format, const std::string& dataset)
    : file_(std::move(path)), format_(format), dataset_(dataset) {
  static_assert(sizeof(double) == 8 && sizeof(std::int64_t) == 8);
  if (format_ == VtkFormat::ascii)
    file_.write(
        fmt::format("<?xml version=\"1.0\"?>\n<VTKFile type=\"{}\" version=\"0.1\" "
                    "byte_order=\"LittleEndian\">\n",
                    dataset_));
  else
    file_.write(
        fmt::format("<?xml version=\"1.0\"?>\n<VTKFile type=\"{}\" version=\"1.0\" "
                    "byte_order=\"LittleEndian\" header_type=\"UInt64\" "
                    "compressor=\"vtkZLibDataCompressor\">\n",
                    dataset_));
}

VtkXmlWriter::~VtkXmlWriter() = default;

void VtkXmlWriter::xml(const std::string& text) { file_.write(text); }

void VtkXmlWriter::array(VtkArray a) {
  if (!a.get && a.values > 0) throw Error(fmt::format("internal: VTK array '{}' without values", a.name));
  if (format_ == VtkFormat::ascii) {
    write_ascii(a);
    return;
  }
  file_.write(open_tag(a, "appended") + " offset=\"");
  const std::uint64_t pos = file_.tell();
  file_.write(kOffsetPlaceholder);
  file_.write("/>\n");
  pending_.push_back({std::move(a), pos});
}

void VtkXmlWriter::write_ascii(const VtkArray& a) {
  std::string s = open_tag(a, "ascii") + ">\n";
  const auto value = [&](std::size_t k) {
    if (a.type == VtkType::Float64)
      fmt::format_to(std::back_inserter(s), "{:.{}g}", a.get(k), a.precision);
    else
      fmt::format_to(std::back_inserter(s), "{}", static_cast<long long>(a.get(k)));
  };
  const std::size_t per_line = static_cast<std::size_t>(std::max(a.components, 1));
  for (std::size_t k = 0; k < a.values; ++k) {
    value(k);
    if (a.layout == AsciiLayout::wrap9)
      s += (k % 9 == 8) ? '\n' : ' ';
    else
      s += (k % per_line == per_line - 1) ? '\n' : ' ';
    if (s.size() >= kAsciiFlush) {
      file_.write(s);
      s.clear();
    }
  }
  if (a.layout == AsciiLayout::wrap9) s += '\n';
  s += "</DataArray>\n";
  file_.write(s);
}

void VtkXmlWriter::write_appended(const Pending& p, std::uint64_t base) {
  const VtkArray& a = p.array;
  const std::uint64_t offset = file_.tell() - base;
  const std::string digits = fmt::format("{}\"{:{}}", offset, "", 20 - fmt::formatted_size("{}", offset));
  file_.patch(p.offset_pos, digits.data(), digits.size());

  const std::size_t size = type_size(a.type);
  const std::size_t per_block = kBlockBytes / size;
  const std::size_t bytes = a.values * size;
  const std::size_t blocks = (a.values + per_block - 1) / per_block;
  std::vector<std::uint64_t> header(3 + blocks);
  header[0] = blocks;
  header[1] = kBlockBytes;
  header[2] = bytes % kBlockBytes;
  const std::uint64_t header_pos = file_.tell();
  file_.write(header.data(), header.size() * sizeof(std::uint64_t));  // block sizes patched below

  const int threads = std::max(1, omp_get_max_threads());
  const std::size_t batch = static_cast<std::size_t>(threads * kBlocksPerThread);
  const std::size_t bound = compressBound(kBlockBytes);
  std::vector<unsigned char> raw(std::min(batch, std::max<std::size_t>(blocks, 1)) * kBlockBytes);
  std::vector<unsigned char> packed(std::min(batch, std::max<std::size_t>(blocks, 1)) * bound);
  std::vector<uLongf> packed_size(batch);
  for (std::size_t b0 = 0; b0 < blocks; b0 += batch) {
    const std::size_t nb = std::min(batch, blocks - b0);
    int failed = 0;
    // Each block is compressed on its own: the bytes do not depend on the number of threads.
#pragma omp parallel for schedule(static) reduction(| : failed) if (nb > 1)
    for (std::size_t j = 0; j < nb; ++j) {
      const std::size_t first = (b0 + j) * per_block;
      const std::size_t count = std::min(per_block, a.values - first);
      unsigned char* in = raw.data() + j * kBlockBytes;
      fill_block(a, first, count, in);
      packed_size[j] = static_cast<uLongf>(bound);
      if (compress2(packed.data() + j * bound, &packed_size[j], in, static_cast<uLong>(count * size),
                    kZlibLevel) != Z_OK)
        failed = 1;
    }
    if (failed) throw Error(fmt::format("internal: zlib failed on the VTK array '{}'", a.name));
    for (std::size_t j = 0; j < nb; ++j) {
      header[3 + b0 + j] = packed_size[j];
      file_.write(packed.data() + j * bound, packed_size[j]);
    }
  }
  file_.patch(header_pos, header.data(), header.size() * sizeof(std::uint64_t));
}

void VtkXmlWriter::commit() {
  if (format_ == VtkFormat::binary) {
    file_.write("<AppendedData encoding=\"raw\">\n_");
    const std::uint64_t base = file_.tell();
    for (const Pending& p : pending_) write_appended(p, base);
    file_.write("\n</AppendedData>\n");
  }
  file_.write("</VTKFile>\n");
  file_.commit();
  pending_.clear();
}

}  // namespace slmsim::io
