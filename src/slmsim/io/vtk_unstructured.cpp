// Point clouds as VTK XML UnstructuredGrid (.vtu) and partitioned UnstructuredGrid (.pvtu).
#include <fmt/format.h>

#include "slmsim/core/error.hpp"
#include "slmsim/core/parallel.hpp"
#include "slmsim/io/output.hpp"
#include "slmsim/io/vtk_xml.hpp"

namespace slmsim::io {

namespace {

// Points [first, first + n) of `points` with their fields, one vertex cell each. The ascii form is
// byte for byte the one of the earlier text-only writer (precision 10 for fields, 12 for points).
void write_vtu_range(const std::filesystem::path& path, const PointView& points, std::size_t first,
                     std::size_t n, const std::vector<Field>& fields, VtkFormat format,
                     std::optional<double> time) {
  if (!parallel::writes_files()) return;  // MPI: rank 0 writes the run's files
  for (const Field& f : fields)
    if (f.count(points.size()) != static_cast<std::size_t>(f.components) * points.size())
      throw Error(fmt::format("internal: field '{}' has {} values for {} points", f.name,
                              f.count(points.size()), points.size()));
  VtkXmlWriter w(path, format, "UnstructuredGrid");
  w.xml("<UnstructuredGrid>\n");
  if (time && format == VtkFormat::binary)
    w.xml(
        fmt::format("<FieldData>\n<DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
                    "format=\"ascii\">\n{:.17g}\n</DataArray>\n</FieldData>\n",
                    *time));
  w.xml(fmt::format("<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n", n, n));
  w.xml("<PointData>\n");
  for (const Field& f : fields) {
    const std::size_t c = static_cast<std::size_t>(f.components);
    w.array({f.name, f.integer ? VtkType::Int64 : VtkType::Float64, f.components, c * n,
             [&f, shift = c * first](std::size_t k) { return f.at(shift + k); }, 10, AsciiLayout::wrap9});
  }
  w.xml("</PointData>\n<Points>\n");
  w.array({"", VtkType::Float64, 3, 3 * n,
           [&points, first](std::size_t k) { return points[first + k / 3][static_cast<int>(k % 3)]; }, 12,
           AsciiLayout::tuple_per_line});
  w.xml("</Points>\n<Cells>\n");
  w.array({"connectivity", VtkType::Int64, 0, n, [](std::size_t k) { return static_cast<double>(k); }, 10,
           AsciiLayout::tuple_per_line});
  w.array({"offsets", VtkType::Int64, 0, n, [](std::size_t k) { return static_cast<double>(k + 1); }, 10,
           AsciiLayout::tuple_per_line});
  w.array({"types", VtkType::UInt8, 0, n, [](std::size_t) { return 1.0; }, 10, AsciiLayout::tuple_per_line});
  w.xml("</Cells>\n</Piece>\n</UnstructuredGrid>\n");
  w.commit();
}

}  // namespace

void write_vtu(const std::filesystem::path& path, const PointView& points, const std::vector<Field>& fields,
               VtkFormat format, std::optional<double> time) {
  write_vtu_range(path, points, 0, points.size(), fields, format, time);
}

std::vector<std::string> write_pvtu(const std::filesystem::path& dir, const std::string& base,
                                    const PointView& points, const std::vector<Field>& fields,
                                    const std::vector<std::size_t>& starts, VtkFormat format) {
  if (starts.size() < 2 || starts.front() != 0 || starts.back() != points.size())
    throw Error("internal: PVTU piece starts must run from 0 to the number of points");
  std::vector<std::string> files;
  std::string pvtu = fmt::format(
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"{}\" "
      "byte_order=\"LittleEndian\"{}>\n<PUnstructuredGrid GhostLevel=\"0\">\n<PPointData>\n",
      format == VtkFormat::binary ? "1.0" : "0.1",
      format == VtkFormat::binary ? " header_type=\"UInt64\"" : "");
  for (const Field& f : fields)
    pvtu += fmt::format("<PDataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\"/>\n",
                        f.integer ? "Int64" : "Float64", f.name, f.components);
  pvtu += "</PPointData>\n<PPoints>\n<PDataArray type=\"Float64\" NumberOfComponents=\"3\"/>\n</PPoints>\n";
  pvtu +=
      "<PCells>\n<PDataArray type=\"Int64\" Name=\"connectivity\"/>\n"
      "<PDataArray type=\"Int64\" Name=\"offsets\"/>\n<PDataArray type=\"UInt8\" "
      "Name=\"types\"/>\n</PCells>\n";
  for (std::size_t k = 0; k + 1 < starts.size(); ++k) {
    if (starts[k + 1] < starts[k]) throw Error("internal: PVTU piece starts must not decrease");
    const std::string name = fmt::format("{}_p{}.vtu", base, k);
    write_vtu_range(dir / name, points, starts[k], starts[k + 1] - starts[k], fields, format, std::nullopt);
    pvtu += fmt::format("<Piece Source=\"{}\"/>\n", name);
    files.push_back(name);
  }
  pvtu += "</PUnstructuredGrid>\n</VTKFile>\n";
  write_file_atomic(dir / (base + ".pvtu"), pvtu);
  files.push_back(base + ".pvtu");
  return files;
}

}  // namespace slmsim::io
