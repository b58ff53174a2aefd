// The Simulation and its parts: the scene factory and grid families, the life cycle, the
// observers of the time loop (steady detector, arrest guard, recorders, an added observer),
// restarts from a given state. Small grids; the physics is tested elsewhere.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "ngf/config/config.hpp"
#include "ngf/errors.hpp"
#include "ngf/scenes/scene.hpp"
#include "ngf/sim/simulation.hpp"

using namespace ngf;

namespace {

CaseConfig small(const std::string& scene, std::vector<std::string> more = {}) {
  std::vector<std::string> sets = scene == "split_bottom" ? std::vector<std::string>{"grid.nr=16", "grid.nz=8"}
                                                          : std::vector<std::string>{"grid.n=40"};
  sets.insert(sets.end(), more.begin(), more.end());
  return load_case_text("[case]\nscene = \"" + scene + "\"\n", "sim_test", sets);
}

// Records every call it gets.
class Recorder final : public Observer {
 public:
  void begin(const TimeLoop& loop) override {
    ++begins;
    cells = loop.model.cells();
  }
  bool after_step(double t, const double*, const double*) override {
    steps.push_back(t);
    return false;
  }
  void at_output(double t, const double*, const double*) override { outputs.push_back(t); }
  void end(double t, const double*, const double*) override { ends.push_back(t); }
  int begins = 0, cells = 0;
  std::vector<double> steps, outputs, ends;
};

}  // namespace

TEST(Scene, FactoryMakesEveryScene) {
  for (const char* s : {"planar_shear", "annular", "chute", "split_bottom"}) {
    const CaseConfig c = small(s);
    const auto scene = Scene::create(c);
    EXPECT_EQ(scene->kind(), c.scene) << s;
    const SceneGrid g = scene->discretize();
    const AntiPlaneModel m(g.spec);
    EXPECT_EQ(m.one_dimensional(), !is_2d(c.scene)) << s;
    EXPECT_EQ(m.size(), static_cast<long>(g.y0.size())) << s;
    EXPECT_EQ(m.size(), static_cast<long>(g.y_estimate.size())) << s;
    EXPECT_GT(g.g_nominal, 0.0) << s;
    // a 1D scene keeps the band solver, the 2D cell the sparse one
    EXPECT_EQ(m.lower_bandwidth(), is_2d(c.scene) ? -1 : 3) << s;
    EXPECT_FALSE(scene->describe().empty());
  }
}

TEST(Scene, SequencingLevelsShrinkToTheCoarsest) {
  const auto one = Scene::create(small("annular", {"grid.n=1600"}));
  std::vector<int> n;
  for (std::optional<GridSize> g = one->grid(); g; g = one->coarser(*g)) n.push_back(g->nx);
  EXPECT_EQ(n, (std::vector<int>{1600, 400, 100}));
  const auto two = Scene::create(small("split_bottom", {"grid.nr=120", "grid.nz=60"}));
  std::vector<std::string> names;
  for (std::optional<GridSize> g = two->grid(); g; g = two->coarser(*g)) names.push_back(g->name());
  EXPECT_EQ(names, (std::vector<std::string>{"120x60", "60x30", "30x15"}));
  const auto off = Scene::create(small("annular", {"grid.n=1600", "solver.sequencing=false"}));
  EXPECT_FALSE(off->coarser(off->grid()));
}

TEST(Scene, ResolvesInitialFluidityFromItsNominalScale) {
  const auto scene = Scene::create(small("annular"));
  const ResolvedValues v = scene->resolved();
  ASSERT_TRUE(v.count("initial.g"));
  EXPECT_DOUBLE_EQ(v.at("initial.g"), 1e-3 * scene->discretize().g_nominal);
  EXPECT_TRUE(Scene::create(small("annular", {"initial.g=0.5"}))->resolved().empty());
}

TEST(Simulation, LifeCycleStagesRunInOrder) {
  Simulation sim(small("annular"));
  EXPECT_THROW(sim.model(), std::logic_error);
  sim.setup();
  EXPECT_EQ(sim.model().cells(), 40);
  const RunResult r = sim.collect();  // runs solve and verify first
  EXPECT_EQ(r.state, EndState::steady);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.summary["state"], "steady");
  EXPECT_EQ(r.summary["scene"], "annular");
  EXPECT_EQ(r.y.size(), 80u);
  EXPECT_NE(r.resolved_case.find("[solver]"), std::string::npos);
}

TEST(Simulation, ObserversSeeTheTimeLoop) {
  Simulation sim(small("annular", {"case.mode=transient", "solver.t_end=5", "solver.output_times=[0, 1, 2, 5]"}));
  auto rec = std::make_shared<Recorder>();
  sim.add_observer(rec);
  const RunResult r = sim.run();
  EXPECT_EQ(rec->begins, 1);
  EXPECT_EQ(rec->cells, 40);
  EXPECT_EQ(rec->outputs, (std::vector<double>{0, 1, 2, 5}));
  ASSERT_EQ(rec->ends.size(), 1u);
  EXPECT_DOUBLE_EQ(rec->ends[0], 5.0);
  EXPECT_TRUE(std::is_sorted(rec->steps.begin(), rec->steps.end()));
  EXPECT_EQ(r.state, EndState::transient);
  // the recorders wrote the series: one entry per output time
  EXPECT_EQ(r.data.times, (std::vector<double>{0, 1, 2, 5}));
  for (const auto& s : r.data.series_scalars) EXPECT_EQ(s.values.size(), 4u) << s.name;
  for (const auto& f : r.data.series_fields) EXPECT_EQ(f.values.size(), 4u * 40u) << f.name;
}

TEST(Simulation, SteadyDetectorEndsTheRunAndThePolishIsReported) {
  Simulation sim(small("annular", {"case.mode=transient-to-steady", "solver.ss_tol=1e-5"}));
  const RunResult r = sim.run();
  EXPECT_EQ(r.state, EndState::steady);
  EXPECT_LT(sim.t_final(), sim.config().solver.t_end);
  EXPECT_TRUE(r.summary.contains("polish_change"));
  // the end state of IDA is kept beside the polished one
  ASSERT_EQ(sim.transient_end_state().size(), r.y.size());
  // the series ends at the time the detector fired
  EXPECT_DOUBLE_EQ(r.data.times.back(), sim.t_final());
}

TEST(Simulation, ArrestGuardStopsACollapsingRun) {
  // a chute thinner than H_stop (about 4.9 mm here) arrests
  Simulation sim(small("chute", {"geometry.H=0.003", "case.mode=transient-to-steady"}));
  const RunResult r = sim.run();
  EXPECT_EQ(r.state, EndState::arrested);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.summary["flowing"], false);
}

TEST(Simulation, RestartsFromAGivenState) {
  Simulation first(small("annular", {"grid.n=400"}));
  const RunResult a = first.run();
  // from the steady state itself, a steady solve needs no correction (and no coarser levels)
  Simulation again(small("annular", {"grid.n=400"}));
  again.set_initial_state(a.y);
  const RunResult b = again.run();
  // both are verified steady states (scaled residual <= ftol = 1e-10): they may differ by ftol
  // times the condition of the Jacobian, measured at about 1e-8 in ln g (BENCHMARKS.md)
  for (std::size_t k = 0; k < a.y.size(); ++k) EXPECT_NEAR(b.y[k], a.y[k], 1e-7 * (1.0 + std::abs(a.y[k])));
  EXPECT_LE(b.summary["stats"]["kinsol"]["newton_iters"].get<long>(), 2);
  EXPECT_EQ(b.summary["solve_path"].get<std::string>().find("100 cells"), std::string::npos) << b.summary["solve_path"];
}

TEST(Simulation, ProgressReporterPrints) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  Simulation sim(small("annular", {"case.mode=transient", "solver.t_end=1"}));
  sim.add_observer(std::make_shared<ProgressReporter>(f, 0.0, 0.0, 0.0));
  sim.run();
  std::rewind(f);
  char buf[256] = {0};
  ASSERT_NE(std::fgets(buf, sizeof buf, f), nullptr);
  EXPECT_NE(std::string(buf).find("steady measure"), std::string::npos) << buf;
  std::fclose(f);
}

TEST(Simulation, NoFlowSteadyStateIsASolverErrorWithAdvice) {
  Simulation sim(small("chute", {"geometry.H=0.003"}));
  try {
    sim.run();
    FAIL() << "a chute below H_stop has no flowing steady state";
  } catch (const SolverError& e) {
    EXPECT_NE(e.advice().find("H_stop"), std::string::npos) << e.advice();
  }
}

namespace {

// Keeps the states the observers are given at the output times, and the model.
class StateRecorder final : public Observer {
 public:
  void begin(const TimeLoop& loop) override { model = &loop.model; }
  void at_output(double t, const double* y, const double*) override {
    times.push_back(t);
    states.emplace_back(y, y + model->size());
  }
  const AntiPlaneModel* model = nullptr;
  std::vector<double> times;
  std::vector<std::vector<double>> states;
};

// max over the momentum rows of |F_w| / w_scale at a state (those rows have no time derivative).
double momentum_residual(const AntiPlaneModel& m, const std::vector<double>& y) {
  std::vector<double> F(m.size());
  EXPECT_EQ(m.residual(0.0, y.data(), nullptr, F.data()), 0);
  double r = 0.0;
  for (int c = 0; c < m.cells(); ++c) r = std::max(r, std::abs(F[AntiPlaneModel::iw(c)]) / m.spec().w_scale);
  return r;
}

const ResultData::Field& series(const RunResult& r, const std::string& name) {
  for (const auto& f : r.data.series_scalars)
    if (f.name == name) return f;
  throw std::runtime_error("no series " + name);
}

}  // namespace

// Written states between IDA's steps are IDA's interpolants; they are made consistent (w solved
// for the written g) before any observer sees them: the momentum residual of every recorded state
// is what detects an interpolant. In a chute the wall stress is fixed by the weight of the layer
// whatever g is, so every written wall stress ratio must also be the final one (since the 1D wall
// flux is carried by the momentum balance from the free surface this holds by construction; it
// guards that reading, while the residual check guards the states).
TEST(Simulation, WrittenTransientStatesSatisfyMomentumBalance) {
  for (const char* scene : {"chute", "planar_shear", "annular"}) {
    SCOPED_TRACE(scene);
    Simulation sim(small(scene, {"case.mode=transient", "grid.cluster=\"low\"", "grid.beta=4"}));
    auto rec = std::make_shared<StateRecorder>();
    sim.add_observer(rec);
    const RunResult r = sim.run();
    ASSERT_GT(rec->states.size(), 10u);
    for (std::size_t k = 0; k < rec->states.size(); ++k)
      EXPECT_LT(momentum_residual(*rec->model, rec->states[k]), 1e-13) << "t = " << rec->times[k];
    EXPECT_LT(momentum_residual(sim.model(), r.y), 1e-13);
    if (std::string(scene) == "chute") {
      const ResultData::Field& ratio = series(r, "wall_stress_ratio");
      for (std::size_t k = 0; k < ratio.values.size(); ++k)
        EXPECT_NEAR(ratio.values[k], ratio.values.back(), 1e-12 * ratio.values.back()) << "t = " << r.data.times[k];
    }
  }
}
