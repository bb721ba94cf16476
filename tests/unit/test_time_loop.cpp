// scenarios::run_time_loop and its parts: the state visitor (one list of fields for checkpoint and
// restore), the step-halving recursion, the output cadence, resume and the failure path, on a toy
// kind (exponential decay, dy/dt = −y, explicit Euler).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "slmsim/scenarios/time_loop.hpp"

using namespace slmsim;
using namespace slmsim::scenarios;

namespace {

struct Toy {
  double y = 1.0;
  std::vector<int> hits{1, 2, 3};
  void serialize(BinaryWriter& w) const { w.put(y); }
  void restore(BinaryReader& r) { y = r.get<double>(); }
};

class Decay final : public FixedStepper {
 public:
  Decay(const io::Scenario& sc, const RunOptions& opt, double dt, double end, long long fail_at = -1)
      : FixedStepper(sc, opt, "points", dt, end), fail_at_(fail_at) {}
  std::vector<std::string> columns() const override { return {"time", "y"}; }
  void advance() override {
    if (step_ == fail_at_) throw Error("toy: failed", ErrorKind::physics);
    y_ -= dt_ * y_;
    ++step_;
  }
  std::vector<double> row(double t) override { return {t, y_}; }
  std::vector<Vec3> point_{Vec3{0, 0, 0}};  // a frame is a view of the state: the point lives here
  Frame frame() override { return {point_, {{"y", 1, false, {y_}}}}; }
  void visit(StateVisitor& v) override {
    v(y_);
    v.outputs();
  }
  std::string resumed_message() const override { return "resumed"; }
  std::string progress_note() override { return {}; }
  FailurePolicy on_failure(const Error&) override { return {true, true, true}; }
  io::Summary summary(const LoopOutputs&, long long steps, double failure_time) override {
    io::Summary s;
    s.set("result.steps", static_cast<std::int64_t>(steps));
    s.set("result.failure_time", failure_time);
    s.set("result.y", y_);
    return s;
  }
  double y_ = 1.0;

 private:
  long long fail_at_;
};

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The number after "key" in a JSON text (NaN if absent).
double json_number(const std::string& json, const std::string& key) {
  std::smatch m;
  const std::regex re("\"" + key + "\"\\s*:\\s*([-+0-9.eE]+)");
  return std::regex_search(json, m, re) ? std::stod(m[1].str()) : std::nan("");
}

std::filesystem::path fresh_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("slmsim_time_loop_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

io::Scenario toy_scenario(double row_interval, double frame_interval) {
  io::Scenario sc;
  sc.kind = "toy";
  sc.output.series_interval = row_interval;
  sc.output.interval = frame_interval;
  sc.output.plot = false;
  sc.output.progress = false;
  sc.checkpoint.wall_interval = 0.0;
  return sc;
}

}  // namespace

TEST(TimeLoopStateVisitor, TheSameCallsWriteAndRestore) {
  LoopOutputs out;
  double a = 1.5;
  std::int32_t b = -7;
  std::vector<double> c{1, 2, 3};
  Toy toy;
  toy.y = 0.25;
  BinaryWriter w;
  const auto visit = [&](StateVisitor& v) {
    v.check(3, "points");
    v(a);
    v(b);
    v.vector(c, 3);
    v.object(toy);
    v.outputs();
  };
  {
    StateVisitor v(w, out);
    EXPECT_FALSE(v.reading());
    visit(v);
  }
  a = 0;
  b = 0;
  c.clear();
  toy.y = 0;
  const auto bytes = w.bytes();
  BinaryReader r(bytes.data(), bytes.size(), "test");
  StateVisitor v(r, out);
  EXPECT_TRUE(v.reading());
  visit(v);
  EXPECT_EQ(a, 1.5);
  EXPECT_EQ(b, -7);
  EXPECT_EQ(c, (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(toy.y, 0.25);
}

TEST(TimeLoopStateVisitor, RejectsAnotherCountOrVectorSize) {
  LoopOutputs out;
  std::vector<double> c{1, 2};
  BinaryWriter w;
  {
    StateVisitor v(w, out);
    v.check(2, "points");
    v.vector(c);
  }
  const auto bytes = w.bytes();
  {
    BinaryReader r(bytes.data(), bytes.size(), "test");
    StateVisitor v(r, out);
    EXPECT_THROW(v.check(3, "points"), Error);
  }
  BinaryReader r(bytes.data(), bytes.size(), "test");
  StateVisitor v(r, out);
  v.check(2, "points");
  EXPECT_THROW(v.vector(c, 3), Error);
}

TEST(TimeLoopHalving, SplitsUntilTheSubstepSucceedsAndCoversTheStep) {
  // A step succeeds only at dt ≤ 1/4: two halvings, four substeps covering dt exactly.
  std::vector<double> done;
  int splits = 0;
  step_with_halving<std::logic_error>(
      1.0, 0, 4,
      [&](double dt, int) {
        if (dt > 0.25) throw Error("too long", ErrorKind::physics);
        done.push_back(dt);
      },
      [&](const Error&, double) { ++splits; }, [](const Error&, double) { return false; });
  EXPECT_EQ(done, (std::vector<double>{0.25, 0.25, 0.25, 0.25}));
  EXPECT_EQ(splits, 3);  // 1 → 2 × 0.5 → 4 × 0.25
}

TEST(TimeLoopHalving, AtTheBottomTheKindMayRepairAndRepeatElseTheErrorStands) {
  int repairs = 0;
  bool repaired = false;
  int attempts = 0;
  step_with_halving<std::logic_error>(
      1.0, 0, 1,
      [&](double, int) {
        ++attempts;
        if (!repaired) throw Error("stiff", ErrorKind::physics);
      },
      [](const Error&, double) {},
      [&](const Error&, double) {
        ++repairs;
        repaired = true;
        return true;
      });
  EXPECT_EQ(repairs, 1);  // the first half failed at the bottom, was repaired and repeated
  EXPECT_EQ(attempts, 1 + 2 + 1);
  const auto fail = [](double, int) { throw Error("stiff", ErrorKind::physics); };
  const auto none = [](const Error&, double) {};
  const auto give_up = [](const Error&, double) { return false; };
  EXPECT_THROW(step_with_halving<std::logic_error>(1.0, 0, 2, fail, none, give_up), Error);
  // An input error and a Final error are never retried.
  int calls = 0;
  EXPECT_THROW(step_with_halving<std::logic_error>(
                   1.0, 0, 3,
                   [&](double, int) {
                     ++calls;
                     throw Error("bad input");
                   },
                   none, give_up),
               Error);
  EXPECT_EQ(calls, 1);
  EXPECT_THROW(step_with_halving<std::logic_error>(
                   1.0, 0, 3,
                   [&](double, int) {
                     ++calls;
                     throw std::logic_error("partly updated");
                   },
                   none, give_up),
               std::logic_error);
  EXPECT_EQ(calls, 2);
}

TEST(TimeLoop, RowsFramesAndTheLastOnesFollowTheCadence) {
  // 10 steps of 0.1; rows every 3 steps (and the last), frames every 5 (and 0).
  const io::Scenario sc = toy_scenario(0.3, 0.5);
  RunOptions opt;
  opt.out_dir = fresh_dir("cadence");
  opt.progress = false;
  Decay toy(sc, opt, 0.1, 1.0);
  const io::Summary s = run_time_loop(sc, opt, toy);
  EXPECT_EQ(json_number(s.json(), "steps"), 10.0) << s.json();
  const std::string csv = read(opt.out_dir / "series.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 5);               // header; steps 0, 3, 6, 9, 10
  EXPECT_TRUE(std::filesystem::exists(opt.out_dir / "points_000002.vtu"));  // steps 0, 5, 10
  EXPECT_FALSE(std::filesystem::exists(opt.out_dir / "points_000003.vtu"));
  EXPECT_TRUE(std::filesystem::exists(opt.out_dir / "summary.json"));
  EXPECT_NEAR(toy.y_, std::pow(0.9, 10), 1e-15);
}

TEST(TimeLoop, AStopAndResumeEndsBitIdentical) {
  io::Scenario sc = toy_scenario(0.2, 0.4);
  RunOptions full;
  full.out_dir = fresh_dir("full");
  full.progress = false;
  Decay a(sc, full, 0.1, 1.0);
  run_time_loop(sc, full, a);

  RunOptions split = full;
  split.out_dir = fresh_dir("split");
  std::ofstream(split.out_dir / "scenario.resolved.toml");  // resume hashes it (empty, as sc.resolved_toml)
  split.stop_at_step = 3;
  Decay b(sc, split, 0.1, 1.0);
  EXPECT_THROW(run_time_loop(sc, split, b), Interrupted);
  EXPECT_FALSE(std::filesystem::exists(split.out_dir / "summary.json"));
  split.stop_at_step = -1;
  split.resume = true;
  Decay c(sc, split, 0.1, 1.0);  // a fresh process: state from the checkpoint only
  run_time_loop(sc, split, c);
  EXPECT_EQ(c.y_, a.y_);
  for (const char* f : {"series.csv", "points.pvd", "points_000001.vtu", "points_000003.vtu"})
    EXPECT_EQ(read(full.out_dir / f), read(split.out_dir / f)) << f;
}

TEST(TimeLoop, APhysicsFailureLeavesRowDiagnosticCheckpointAndSummary) {
  const io::Scenario sc = toy_scenario(0.5, 0.5);
  RunOptions opt;
  opt.out_dir = fresh_dir("failure");
  opt.progress = false;
  Decay toy(sc, opt, 0.1, 1.0, 4);  // step 5 fails
  EXPECT_THROW(run_time_loop(sc, opt, toy), Error);
  const std::string csv = read(opt.out_dir / "series.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 2);  // step 0 and the failing step's row
  EXPECT_TRUE(std::filesystem::exists(opt.out_dir / "diagnostic.vtu"));
  EXPECT_TRUE(std::filesystem::exists(opt.out_dir / "checkpoint_000000000005.bin"));
  const std::string summary = read(opt.out_dir / "summary.json");
  EXPECT_EQ(json_number(summary, "failure_time"), 0.4) << summary;
  EXPECT_EQ(json_number(summary, "steps"), 4.0) << summary;
}
