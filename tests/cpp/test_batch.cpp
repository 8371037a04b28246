// run_batch (batch.hpp) and simulate_metrics (metrics.hpp): a metrics-only run equals the
// metrics of the stored run bit for bit; a batch gives every run the metrics of that run
// alone for 1, 2 and 4 threads, in any completion order; failures become statuses with
// their messages; the sink is serialized and its exception stops the batch.
#include "test_helpers.hpp"

#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <thread>

using namespace auvtrack;
using namespace auvtrack_test;

namespace {

const VehicleParams kPaper = VehicleParams::paper();

ControllerPtr look_ahead(double kp = 25.0) {
  return std::make_shared<InverseDynamicsController>(kPaper, Vector2(kp, kp), Vector2(5, 5), 1.0);
}

/// Bitwise equality of two metrics (NaN equal to NaN), naming the first difference.
::testing::AssertionResult same(const Metrics& a, const Metrics& b) {
  if (a.size() != b.size()) return ::testing::AssertionFailure() << "sizes differ";
  for (std::size_t k = 0; k < a.size(); ++k) {
    const bool both_nan = std::isnan(a[k].second) && std::isnan(b[k].second);
    if (a[k].first != b[k].first || !(a[k].second == b[k].second || both_nan))
      return ::testing::AssertionFailure()
             << a[k].first << " = " << a[k].second << " vs " << b[k].first << " = " << b[k].second;
  }
  return ::testing::AssertionSuccess();
}

double value(const Metrics& m, const std::string& key) {
  for (const auto& [k, v] : m)
    if (k == key) return v;
  throw std::out_of_range(key);
}

/// A mix: gains, initial errors, paths, a current, a limited controller, a window.
std::vector<BatchRun> mixed_runs() {
  std::vector<BatchRun> runs;
  for (int i = 0; i < 7; ++i) {
    BatchRun r;
    r.plant = kPaper;
    r.path = (i % 3 == 2) ? figure_eight() : circle();
    r.controller = look_ahead(15.0 + 5.0 * i);
    r.t_end = 30.0 + i;
    r.dt = 0.1;
    r.initial = InitialCondition::from_pose_error(Vector3(0.5, 1.0 - 0.2 * i, 0.3));
    runs.push_back(r);
  }
  runs[1].setup.current = std::make_shared<ConstantCurrent>(0.1, 0.4);
  runs[1].setup.known_current = runs[1].setup.current;
  ActuatorLimits lim;
  lim.F_u_max = 150.0;
  runs[4].controller =
      std::make_shared<InverseDynamicsController>(kPaper, Vector2(25, 25), Vector2(5, 5), 0.8, lim);
  MetricsOptions o = MetricsOptions::for_controller(*runs[5].controller, runs[5].path);
  o.window = std::make_pair(2.5, 20.0);
  runs[5].metrics = o;
  return runs;
}

std::map<std::size_t, BatchOutcome> collect(const std::vector<BatchRun>& runs, unsigned threads) {
  std::map<std::size_t, BatchOutcome> out;
  run_batch(runs, threads, [&out](const BatchOutcome& o) {
    EXPECT_TRUE(out.emplace(o.index, o).second) << "run " << o.index << " reported twice";
  });
  return out;
}

}  // namespace

TEST(SimulateMetrics, EqualsTheMetricsOfTheStoredRunBitForBit) {
  ActuatorLimits lim;
  lim.F_u_max = 150.0;
  const auto ctrl =
      std::make_shared<InverseDynamicsController>(kPaper, Vector2(25, 25), Vector2(5, 5), 0.7, lim);
  const InitialCondition ic = InitialCondition::from_pose_error(Vector3(0.5, 1.0, 1.0));
  for (const PathPtr& path : {circle(), figure_eight(), decaying_line(50.0)}) {
    MetricsOptions o = MetricsOptions::for_controller(*ctrl, path);
    o.window = std::make_pair(1.05, 59.3);
    o.set_band("e_p", 0.05);
    const MetricsRun live = simulate_metrics(kPaper, path, ctrl, 60.0, 0.1, o, ic);
    const SimulationResult stored = simulate(kPaper, path, ctrl, 60.0, 0.1, ic);
    EXPECT_TRUE(same(live.metrics, compute_metrics(stored.samples, o)));
    EXPECT_EQ(live.stats.steps, stored.stats.steps);
    EXPECT_EQ(live.stats.rhs_evaluations, stored.stats.rhs_evaluations);
    EXPECT_GT(value(live.metrics, "e_p_iae"), 0.1);  // a real transient
    EXPECT_GT(value(live.metrics, "F_u_saturated_fraction"), 0.0);
  }
}

TEST(SimulateMetrics, ObserverSeesEverySampleAndRejectsBadOptions) {
  std::size_t seen = 0;
  const auto ctrl = look_ahead();
  simulate_metrics(kPaper, circle(), ctrl, 10.0, 0.5, MetricsOptions::for_controller(*ctrl),
                   InitialCondition::on_reference(), {}, {}, [&seen](double) { ++seen; });
  EXPECT_EQ(seen, 21u);
  MetricsOptions late;
  late.window = std::make_pair(5.0, 20.0);  // beyond t_end
  EXPECT_TRUE(
      throws_invalid([&] { simulate_metrics(kPaper, circle(), ctrl, 10.0, 0.5, late); }, "window"));
  MetricsOptions bad;
  bad.lookahead = -1.0;
  EXPECT_TRUE(throws_invalid([&] { simulate_metrics(kPaper, circle(), ctrl, 10.0, 0.5, bad); },
                             "lookahead"));
}

TEST(Batch, EveryThreadCountGivesTheSerialMetricsOfEachRun) {
  const std::vector<BatchRun> runs = mixed_runs();
  std::vector<Metrics> serial;
  for (const BatchRun& r : runs) {
    const MetricsOptions o =
        r.metrics ? *r.metrics : MetricsOptions::for_controller(*r.controller, r.path);
    serial.push_back(simulate_metrics(r.plant, r.path, r.controller, r.t_end, r.dt, o, r.initial,
                                      r.setup, r.disturbance)
                         .metrics);
  }
  // the runs differ (else equality would prove nothing)
  EXPECT_NE(value(serial[0], "e_p_iae"), value(serial[3], "e_p_iae"));
  EXPECT_NE(value(serial[1], "e_p_rms"), value(serial[0], "e_p_rms"));
  for (unsigned threads : {1u, 2u, 4u}) {
    const auto out = collect(runs, threads);
    ASSERT_EQ(out.size(), runs.size()) << threads << " threads";
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const BatchOutcome& o = out.at(i);
      EXPECT_EQ(o.status, BatchStatus::Ok) << o.message;
      EXPECT_EQ(o.message, "");
      EXPECT_TRUE(same(o.metrics, serial[i])) << "run " << i << ", " << threads << " threads";
      EXPECT_GT(o.stats.steps, 0);
    }
  }
}

TEST(Batch, FailuresAreStatusesAndTheOtherRunsFinish) {
  std::vector<BatchRun> runs = mixed_runs();
  runs.resize(5);
  // 1: infeasible (the path's speed decays to zero); 2: CVODE gives up; 3: a bad grid;
  // 4: no controller.
  runs[1].path = decaying_line(1.0);
  runs[1].setup.reference_start.gamma0 = 0.1;
  runs[1].t_end = 5.0;
  runs[1].dt = 0.01;
  runs[1].setup.current = nullptr;
  runs[1].setup.known_current = nullptr;
  runs[2].setup.solver.max_steps = 1;
  runs[2].dt = runs[2].t_end;
  runs[3].dt = -0.1;
  runs[4].controller = nullptr;
  for (unsigned threads : {1u, 2u, 4u}) {
    const auto out = collect(runs, threads);
    ASSERT_EQ(out.size(), runs.size());
    EXPECT_EQ(out.at(0).status, BatchStatus::Ok) << out.at(0).message;
    EXPECT_GT(value(out.at(0).metrics, "e_p_rms"), 0.0);
    EXPECT_EQ(out.at(1).status, BatchStatus::Infeasible) << out.at(1).message;
    EXPECT_TRUE(contains(out.at(1).message, "InfeasibleReference: ")) << out.at(1).message;
    EXPECT_TRUE(contains(out.at(1).message, "reached zero")) << out.at(1).message;
    EXPECT_EQ(out.at(2).status, BatchStatus::SolverError) << out.at(2).message;
    EXPECT_TRUE(contains(out.at(2).message, "CV_TOO_MUCH_WORK")) << out.at(2).message;
    EXPECT_EQ(out.at(3).status, BatchStatus::InvalidArgument) << out.at(3).message;
    EXPECT_TRUE(contains(out.at(3).message, "dt")) << out.at(3).message;
    EXPECT_EQ(out.at(4).status, BatchStatus::InvalidArgument);
    EXPECT_TRUE(contains(out.at(4).message, "controller")) << out.at(4).message;
    for (std::size_t i = 1; i < runs.size(); ++i) EXPECT_TRUE(out.at(i).metrics.empty());
  }
  EXPECT_STREQ(to_string(BatchStatus::SolverError), "solver_error");
  EXPECT_STREQ(to_string(BatchStatus::Infeasible), "infeasible");
}

TEST(Batch, SinkCallsAreSerializedAndItsExceptionStopsTheBatch) {
  std::vector<BatchRun> runs = mixed_runs();
  for (int k = 0; k < 2; ++k) runs.insert(runs.end(), runs.begin(), runs.begin() + 7);
  std::atomic<int> inside{0}, overlap{0}, calls{0};
  std::set<std::thread::id> ids;
  run_batch(runs, 4, [&](const BatchOutcome&) {
    if (inside.fetch_add(1) != 0) ++overlap;
    ids.insert(std::this_thread::get_id());  // unguarded: safe only because calls are serialized
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ++calls;
    inside.fetch_sub(1);
  });
  EXPECT_EQ(calls.load(), int(runs.size()));
  EXPECT_EQ(overlap.load(), 0);
  EXPECT_GE(ids.size(), 1u);

  int handed = 0;
  EXPECT_THROW(run_batch(runs, 2,
                         [&handed](const BatchOutcome&) {
                           ++handed;
                           throw std::runtime_error("sink full");
                         }),
               std::runtime_error);
  EXPECT_EQ(handed, 1);  // no outcome after the first exception

  EXPECT_TRUE(throws_invalid([&] { run_batch(runs, 2, BatchSink{}); }, "sink"));
  int none = 0;
  run_batch({}, 4, [&none](const BatchOutcome&) { ++none; });
  EXPECT_EQ(none, 0);
}
