#include "slmsim/io/output.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "slmsim/core/error.hpp"
#include "slmsim/core/parallel.hpp"
#include "slmsim/io/vtk_xml.hpp"

namespace slmsim::io {

namespace fs = std::filesystem;

void write_file_atomic(const fs::path& path, const std::string& contents) {
  if (!parallel::writes_files()) return;  // MPI: rank 0 writes the run's files
  const fs::path tmp = path.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw Error(fmt::format("{}: cannot write: {}", tmp.string(), std::strerror(errno)));
  std::size_t done = 0;
  while (done < contents.size()) {
    const ssize_t w = ::write(fd, contents.data() + done, contents.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw Error(fmt::format("{}: write failed: {}", tmp.string(), std::strerror(err)));
    }
    done += static_cast<std::size_t>(w);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw Error(fmt::format("{}: cannot flush to disk", tmp.string()));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw Error(fmt::format("{}: cannot rename into place: {}", path.string(), std::strerror(err)));
  }
}

void prepare_output_directory(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(fmt::format("output folder '{}': cannot be created: {}", dir.string(), ec.message()));
  if (!fs::is_directory(dir))
    throw Error(fmt::format("output folder '{}': exists and is not a folder", dir.string()));
  const fs::path probe = dir / ".slmsim-write-test";
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0)
    throw Error(fmt::format("output folder '{}': cannot be written: {}", dir.string(), std::strerror(errno)));
  ::close(fd);
  ::unlink(probe.c_str());
}

void remove_previous_outputs(const fs::path& dir) {
  // summary.json first: it is the completion marker of a run.
  std::error_code ec;
  fs::remove(dir / "summary.json", ec);
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    const std::string ext = entry.path().extension().string();
    if (entry.is_directory() && name == "frames") {  // the per-frame pictures (output.render_frames)
      for (const auto& f : fs::directory_iterator(entry.path(), ec))
        if (f.path().extension() == ".png") fs::remove(f.path(), ec);
      fs::remove(entry.path(), ec);  // only if empty: a user's own files stay
      continue;
    }
    if (!entry.is_regular_file()) continue;
    if (ext == ".vtu" || ext == ".pvd" || ext == ".vtp" || ext == ".csv" || ext == ".png" || ext == ".tmp" ||
        ext == ".data" || ext == ".dump" || ext == ".pvtu" || name == "scenario.resolved.toml" ||
        (name.rfind("checkpoint_", 0) == 0 && ext == ".bin"))
      fs::remove(entry.path(), ec);
  }
}

namespace {
void append_values(std::string& s, const Field& f, std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) {
    if (f.integer)
      fmt::format_to(std::back_inserter(s), "{}", static_cast<long long>(f.at(i)));
    else
      fmt::format_to(std::back_inserter(s), "{:.10g}", f.at(i));
    s += (i % 9 == 8) ? '\n' : ' ';
  }
  s += '\n';
}
}  // namespace

std::string vtu_points(const PointView& points, const std::vector<Field>& fields) {
  const std::size_t n = points.size();
  std::string s;
  s.reserve(200 * n + 1024);
  s += "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" "
       "byte_order=\"LittleEndian\">\n";
  fmt::format_to(std::back_inserter(s),
                 "<UnstructuredGrid>\n<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n", n, n);
  s += "<PointData>\n";
  for (const Field& f : fields) {
    if (f.count(n) != static_cast<std::size_t>(f.components) * n)
      throw Error(fmt::format("internal: field '{}' has {} values for {} points", f.name, f.count(n), n));
    fmt::format_to(std::back_inserter(s),
                   "<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"ascii\">\n",
                   f.integer ? "Int64" : "Float64", f.name, f.components);
    append_values(s, f, f.count(n));
    s += "</DataArray>\n";
  }
  s += "</PointData>\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& p = points[i];
    fmt::format_to(std::back_inserter(s), "{:.12g} {:.12g} {:.12g}\n", p.x, p.y, p.z);
  }
  s +=
      "</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) fmt::format_to(std::back_inserter(s), "{}\n", i);
  s += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) fmt::format_to(std::back_inserter(s), "{}\n", i + 1);
  s += "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) s += "1\n";
  s += "</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  return s;
}

void PvdSeries::write_frame(double time, const PointView& points, const std::vector<Field>& fields) {
  const std::string name = fmt::format("{}_{:06d}.vtu", base_, times_.size());
  write_vtu(dir_ / name, points, fields, format_, time);
  times_.push_back(time);
  files_.push_back(name);
  std::string pvd = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  for (std::size_t i = 0; i < times_.size(); ++i)
    fmt::format_to(std::back_inserter(pvd), "<DataSet timestep=\"{:.10g}\" part=\"0\" file=\"{}\"/>\n",
                   times_[i], files_[i]);
  pvd += "</Collection>\n</VTKFile>\n";
  write_file_atomic(dir_ / (base_ + ".pvd"), pvd);
}

void PvdSeries::serialize(BinaryWriter& w) const {
  w.put_vector(times_);
  w.put<std::uint64_t>(files_.size());
  for (const auto& f : files_) w.put_string(f);
}

void PvdSeries::restore(BinaryReader& r) {
  times_ = r.get_vector<double>();
  const auto n = r.get<std::uint64_t>();
  if (n != times_.size()) throw Error("checkpoint: inconsistent frame list");
  files_.clear();
  for (std::uint64_t k = 0; k < n; ++k) files_.push_back(r.get_string());
}

void CsvSeries::serialize(BinaryWriter& w) const {
  w.put<std::uint64_t>(rows_.size());
  for (const auto& row : rows_) w.put_string(row);
}

void CsvSeries::restore(BinaryReader& r) {
  const auto n = r.get<std::uint64_t>();
  rows_.clear();
  for (std::uint64_t k = 0; k < n; ++k) rows_.push_back(r.get_string());
}

CsvSeries::CsvSeries(fs::path path, std::vector<std::string> columns)
    : path_(std::move(path)), columns_(std::move(columns)) {}

void CsvSeries::add_row(const std::vector<double>& values) {
  if (values.size() != columns_.size())
    throw Error(
        fmt::format("internal: CSV row has {} values for {} columns", values.size(), columns_.size()));
  std::string row;
  for (std::size_t i = 0; i < values.size(); ++i)
    fmt::format_to(std::back_inserter(row), "{}{:.10g}", i ? "," : "", values[i]);
  rows_.push_back(std::move(row));
}

void CsvSeries::flush() const {
  std::string s = fmt::format("{}\n", fmt::join(columns_, ","));
  for (const auto& r : rows_) {
    s += r;
    s += '\n';
  }
  write_file_atomic(path_, s);
}

}  // namespace slmsim::io
