#include "slmsim/scenarios/plots.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>

#include <cstdlib>
#include <vector>

#include "slmsim/core/parallel.hpp"
#include "slmsim/source_dir.hpp"

extern char** environ;

namespace slmsim::scenarios {

bool run_python_tool(const std::string& script_name, const std::vector<std::string>& tool_args) {
  const std::filesystem::path script = std::filesystem::path(SLMSIM_SOURCE_DIR) / "tools" / script_name;
  if (!std::filesystem::exists(script)) {
    spdlog::warn("{} not found", script.string());
    return false;
  }
  // Debian's matplotlib and VTK live with /usr/bin/python3; no shell is involved (no quoting issues).
  const std::string python = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  std::vector<std::string> args{python, script.string()};
  args.insert(args.end(), tool_args.begin(), tool_args.end());
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  int status = -1;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc == 0) waitpid(pid, &status, 0);
  return rc == 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

bool run_plot_tool(const std::string& script_name, const std::filesystem::path& csv,
                   const std::filesystem::path& png, const std::string& title) {
  if (!parallel::writes_files()) return false;  // MPI: rank 0 plots
  if (run_python_tool(script_name, {csv.string(), png.string(), "--title", title})) return true;
  spdlog::warn("plot skipped: tools/{} failed (is python3-matplotlib installed?)", script_name);
  return false;
}

void render_picture(io::Summary& s, const io::Scenario& scenario, const RunOptions& options) {
  if (!scenario.output.plot || !scenario.output.render || !scenario.output.vtu) return;
  if (!parallel::writes_files()) return;  // MPI: rank 0 renders
  // SLMSIM_RENDER=off: no pictures (batch machines, test suites), as output.render = false.
  if (const char* env = std::getenv("SLMSIM_RENDER"); env && std::string(env) == "off") return;
  const auto png = options.out_dir / "picture.png";
  std::vector<std::string> args{options.out_dir.string(),
                                png.string(),
                                "--kind",
                                scenario.kind,
                                "--title",
                                scenario.kind + (scenario.title.empty() ? "" : ": " + scenario.title)};
  if (scenario.output.render_frames) args.emplace_back("--frames");
  if (!run_python_tool("render.py", args)) {
    spdlog::warn(
        "picture skipped: tools/render.py failed (needs python3-vtk9 and, without a display, xvfb; "
        "`/usr/bin/python3 tools/render.py {} {} --kind {}` shows why)",
        options.out_dir.string(), png.string(), scenario.kind);
    return;
  }
  s.set("output.picture", "picture.png");
  if (scenario.output.render_frames) s.set("output.picture_frames", "frames/picture_NNNNNN.png");
}

bool plot_series(const std::filesystem::path& csv, const std::filesystem::path& png,
                 const std::string& title) {
  return run_plot_tool("plot_series.py", csv, png, title);
}

void describe_series_outputs(io::Summary& s, const io::Scenario& scenario, const RunOptions& options,
                             const io::PvdSeries& frames, const std::string& plot_title) {
  s.set("output.frames", frames.frames());
  if (scenario.output.vtu) s.set("output.pvd", frames.basename() + ".pvd");
  s.set("output.series", "series.csv");
  if (scenario.output.plot &&
      plot_series(options.out_dir / "series.csv", options.out_dir / "series.png", plot_title))
    s.set("output.plot", "series.png");
  render_picture(s, scenario, options);
}

}  // namespace slmsim::scenarios
