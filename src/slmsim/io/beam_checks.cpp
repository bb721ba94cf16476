#include "slmsim/io/beam_checks.hpp"

#include <fmt/format.h>

#include <cmath>

#include "slmsim/io/toml_reader.hpp"

namespace slmsim::io {

namespace {

// Where the beam axis through focal point p along d crosses the plane z = top.
Vec3 on_top(const Vec3& p, const Vec3& d, double top) {
  if (!(std::fabs(d.z) > 0.5)) return p;
  return p + ((top - p.z) / d.z) * d;
}

}  // namespace

bool check_beam_path(TomlReader& b, const laser::Beam& beam, const Vec3& lo, const Vec3& hi, double end_time,
                     const std::string& body) {
  if (!beam.path || beam.path->empty()) return false;
  const laser::ScanPath& path = *beam.path;
  const bool from_file = b.has("scan_path");
  const std::string key = from_file ? "scan_path" : "track_end";
  const std::string file = from_file ? b.file_path("scan_path") : std::string{};
  const auto& segs = path.segments();
  const double R = beam.radius;
  const Vec3 d = normalized(beam.direction);
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const auto& s = segs[i];
    if (!(s.power > 0.0) || !(path.end_time(i) > path.start_time(i))) continue;  // not an exposure
    const Vec3 ends[2] = {s.mode == laser::SegmentMode::line ? path.start_point(i) : s.target, s.target};
    for (const Vec3& e : ends) {
      const Vec3 at = on_top(e, d, hi.z);
      if (at.x >= lo.x - R && at.x <= hi.x + R && at.y >= lo.y - R && at.y <= hi.y + R) continue;
      const std::string where = from_file ? fmt::format("{}:{}: segment {}", file, s.source_line, i + 1)
                                          : fmt::format("the track (segment {})", i + 1);
      b.fail(key,
             fmt::format(
                 "{} ({} at {:g} W, t = {:g} to {:g} s) puts the beam axis at x = {:g}, y = {:g} m, off {}, "
                 "which spans x in [{:g}, {:g}], y in [{:g}, {:g}] m (beam radius {:g} m); every exposure "
                 "segment (power > 0) must lie over {}",
                 where, s.mode == laser::SegmentMode::line ? "line" : "spot", s.power, path.start_time(i),
                 path.end_time(i), at.x, at.y, body, lo.x, hi.x, lo.y, hi.y, R, body));
    }
  }
  if (b.context() && path.duration() > end_time * (1.0 + 1e-12)) {
    const double all = beam.energy(0.0, path.duration()), run = beam.energy(0.0, end_time);
    b.context()->notes.push_back(fmt::format(
        "beam.{}: the scan path{} takes {:g} s but time.end = {:g} s: the run stops part-way and the beam "
        "delivers {:.4g} J of the path's {:.4g} J ({:.0f} %); set time.end = {:g} to run all of it",
        key, from_file ? " " + file : std::string{}, path.duration(), end_time, run, all,
        all > 0 ? 100.0 * run / all : 100.0, path.duration()));
  }
  return true;
}

}  // namespace slmsim::io
