#include "slmsim/scenarios/sweep.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "slmsim/core/error.hpp"
#include "slmsim/core/parallel.hpp"
#include "slmsim/io/checkpoint.hpp"
#include "slmsim/io/output.hpp"
#include "slmsim/scenarios/plots.hpp"
#include "slmsim/scenarios/runner.hpp"

namespace slmsim::scenarios {

namespace {

// The numbers of a summary.json, in the order of the file (ordered_json keeps it: the default
// columns of sweep.csv come in that order).
void flatten(const nlohmann::ordered_json& node, const std::string& path,
             std::vector<std::pair<std::string, double>>& out) {
  if (node.is_object()) {
    for (const auto& [key, value] : node.items()) flatten(value, path.empty() ? key : path + "." + key, out);
  } else if (node.is_boolean()) {
    out.emplace_back(path, node.get<bool>() ? 1.0 : 0.0);  // flags (e.g. result.failed) as 1 / 0
  } else if (node.is_number()) {
    out.emplace_back(path, node.get<double>());
  }  // strings (also "nan", "inf"), arrays and nulls are not columns
}

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The swept value as a CSV cell: quotes of a TOML string dropped, numbers at 12 digits (0.3, not 0.2999…).
std::string value_cell(std::string v) {
  if (v.size() >= 2 && (v.front() == '"' || v.front() == '\'') && v.back() == v.front())
    v = v.substr(1, v.size() - 2);
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (!v.empty() && end == v.c_str() + v.size()) v = fmt::format("{:.12g}", x);
  return csv_cell(v);
}

}  // namespace

std::string csv_cell(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string r(1, '"');
  for (char c : text) {
    r += c;
    if (c == '"') r += c;
  }
  r += '"';
  return r;
}

std::vector<std::pair<std::string, double>> summary_numbers(const std::string& json) {
  std::vector<std::pair<std::string, double>> out;
  nlohmann::ordered_json root;
  try {
    root = nlohmann::ordered_json::parse(json);
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("summary.json: malformed ({})", e.what()));
  }
  flatten(root, "", out);
  return out;
}

io::Summary run_sweep(const io::Scenario& scenario, const RunOptions& options) {
  const auto& sw = scenario.sweep;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::vector<std::pair<std::string, double>>> results;
  std::vector<std::size_t> failed;
  for (std::size_t i = 0; i < sw.runs.size(); ++i) {
    RunOptions o = options;
    o.out_dir = options.out_dir / fmt::format("run_{:03d}", i);
    const auto summary_file = o.out_dir / "summary.json";
    io::Scenario sub = io::load_scenario_text(sw.runs[i], scenario.file);
    std::string which;
    for (std::size_t k = 0; k < sw.keys.size(); ++k)
      which += fmt::format("{}{} = {}", k ? ", " : "", sw.keys[k], sw.values[i][k]);
    spdlog::info("sweep {}/{}: {} -> {}", i + 1, sw.runs.size(), which, o.out_dir.string());
    if (options.resume && std::filesystem::exists(summary_file)) {
      spdlog::info("sweep: run {} finished earlier; its summary is reused", i);
    } else {
      o.resume = options.resume && !io::list_checkpoints(o.out_dir).empty();
      o.overwrite = !o.resume;  // the sweep as a whole was checked (a run_NNN of it is replaced)
      try {
        run(sub, o);          // a single run (sub has no [sweep]): the kind registry's runner
        parallel::barrier();  // MPI: rank 0 has written the run's summary
      } catch (const Error& e) {
        parallel::barrier();
        // A physics failure of one run (e.g. Newton at a high laser power) is a result of the
        // study: the run's summary says result.failed; the sweep goes on and exits with status 3.
        if (e.kind() != ErrorKind::physics || !std::filesystem::exists(summary_file)) throw;
        spdlog::warn("sweep: run {} failed: {}", i, e.what());
        failed.push_back(i);
      }
    }
    results.push_back(summary_numbers(read_text(summary_file)));
  }
  // Columns: as listed, else every number under result.* plus energy.absorbed and the wall time.
  std::vector<std::string> columns = sw.columns;
  if (columns.empty()) {
    for (const auto& r : results)
      for (const auto& [k, v] : r) {
        const bool wanted = k.rfind("result.", 0) == 0 || k == "energy.absorbed" ||
                            k == "energy.balance_error_relative" || k == "timing.total_seconds";
        if (wanted && std::find(columns.begin(), columns.end(), k) == columns.end()) columns.push_back(k);
      }
  }
  std::string csv = "run";
  for (const auto& k : sw.keys) {
    csv += ',';
    csv += csv_cell(k);
  }
  for (const auto& c : columns) {
    csv += ',';
    csv += csv_cell(c);
  }
  csv += "\n";
  for (std::size_t i = 0; i < results.size(); ++i) {
    csv += fmt::format("{}", i);
    for (const auto& v : sw.values[i]) {
      csv += ',';
      csv += value_cell(v);
    }
    for (const auto& c : columns) {
      csv += ",";
      const auto it =
          std::find_if(results[i].begin(), results[i].end(), [&](const auto& kv) { return kv.first == c; });
      if (it != results[i].end())
        csv += fmt::format("{:.10g}", it->second);
      else if (i == 0)
        spdlog::warn("sweep: run {} has no summary value '{}'", i, c);
    }
    csv += "\n";
  }
  io::write_file_atomic(options.out_dir / "sweep.csv", csv);
  io::Summary s;
  describe_run(s, scenario, options);
  s.set("sweep.key", sw.label());
  s.list("sweep.keys");
  for (const auto& k : sw.keys) s.append("sweep.keys", k);
  s.set("sweep.mode", sw.mode);
  s.set("sweep.runs", sw.runs.size());
  s.set("sweep.columns", static_cast<std::int64_t>(columns.size()));
  s.set("sweep.failed_runs", failed.size());
  s.set("output.csv", "sweep.csv");
  if (scenario.output.plot) {
    const std::string title =
        "sweep of " + sw.label() + (scenario.title.empty() ? "" : ": " + scenario.title);
    if (run_python_tool("plot_sweep.py",
                        {(options.out_dir / "sweep.csv").string(), (options.out_dir / "sweep.png").string(),
                         "--title", title, "--keys", std::to_string(sw.keys.size()), "--mode", sw.mode}))
      s.set("output.plot", "sweep.png");
    else
      spdlog::warn("plot skipped: tools/plot_sweep.py failed (is python3-matplotlib installed?)");
  }
  s.set("timing.total_seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  s.write(options.out_dir / "summary.json");
  spdlog::info("sweep of {}: {} runs, {}/sweep.csv", sw.label(), sw.runs.size(), options.out_dir.string());
  if (!failed.empty())
    throw Error(
        fmt::format("sweep of {}: {} of {} runs failed (run {}); sweep.csv lists them with result.failed = 1",
                    sw.label(), failed.size(), sw.runs.size(), fmt::join(failed, ", ")),
        ErrorKind::physics);
  return s;
}

}  // namespace slmsim::scenarios
