// The speed suite of issue 9, in one run on one machine, every figure a ratio
// or a median of interleaved repeats:
//   floor        engine Jacobian per sample against the hand-derived analytic DH Jacobian
//   settings     `calib bench` on seed-1 Exp 1 (best setting, numeric-difference baseline)
//   peer         the same problem in numpy + scipy.optimize.least_squares (bench/peers/numpy_peer.py)
//   ipopt        the same problem as an NLP in IPOPT (bench/ipopt_peer, when built)
//   scaling      300 -> 100 000 samples, one arm -> upper body: time and peak memory
//   monte_carlo  200 draws of the Cramér-Rao study on 1 and 2 threads
//   run          the whole `calib run` of Exp 1 (report and plots included), wall time
//   tracker      the simulated laser-tracker job: LM against dogleg
// Writes DIR/suite.json, suite.md, suite.html, plots/*.svg and settings/ (the
// `calib bench` output); prints progress and the targets table.
//   build/bin/bench_suite --out DIR [--sections floor,settings,...] [--quick]
#include <gflags/gflags.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "bench/program.h"
#include "bench/suite/floor.h"
#include "bench/suite/peer.h"
#include "bench/suite/process.h"
#include "bench/suite/scaling.h"
#include "calib/analysis/monte_carlo.h"
#include "calib/analysis/settings_bench.h"
#include "calib/engine/job.h"
#include "calib/engine/solve.h"
#include "calib/report/bench_report.h"
#include "calib/report/report.h"
#include "calib/report/svg.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/output_folder.h"
#include "models/base/errors.h"
#include "models/base/format.h"

DEFINE_string(out, "", "Output folder (created; an older suite output there is replaced, nothing else).");
DEFINE_string(sections,
              "floor,settings,peer,ipopt,scaling,monte_carlo,run,tracker",
              "Comma-separated sections to run.");
DEFINE_bool(quick, false, "Small sizes and single repeats: checks that every section runs (no figures to quote).");
DEFINE_string(python, "/usr/bin/python3", "Python with numpy and scipy (Debian's python3-scipy) for the peer.");
DEFINE_string(scaling_case, "", "Internal: run one scaling case SET:SAMPLES in this process and print its JSON.");

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kSource = CALIB_SOURCE_DIR;

struct Target {
  std::string name, target, measured;
  bool met = false;
};

struct Suite {
  json sections = json::object();
  std::vector<Target> targets;
  calib::Report report{"Bench suite"};
  std::vector<std::string> notes;  // sections skipped, and why
};

class ProgressReporter : public calib::Reporter {
 public:
  void Progress(const std::string& line) override { std::fprintf(stderr, "%s\n", line.c_str()); }
  void Warning(const std::string& text) override { std::fprintf(stderr, "%s\n", text.c_str()); }
};

using calib::Fmt;

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string Range(const std::vector<double>& v, double scale, const char* format) {
  if (v.empty()) return "-";
  return Fmt(format, Median(v) * scale) + " (" + Fmt(format, *std::min_element(v.begin(), v.end()) * scale) + "–" +
         Fmt(format, *std::max_element(v.begin(), v.end()) * scale) + ")";
}

calib::CalibrationProblem LoadExample(const std::string& relative) {
  return calib::LoadJob(kSource + "/" + relative, calib::SilentReporter());
}

std::string SelfPath() { return fs::read_symlink("/proc/self/exe").string(); }

// ---------------------------------------------------------------- floor
void Floor(Suite& suite) {
  const calib::CalibrationProblem p = LoadExample("examples/seed1/exp1.json");
  const calib::bench::FloorResult r = calib::bench::MeasureJacobianFloor(p, FLAGS_quick ? 3 : 21);
  json rows = json::array();
  std::vector<std::vector<std::string>> table;
  for (const calib::bench::FloorRow& row : r.rows) {
    rows.push_back(
        {{"method", row.method}, {"per_sample_s", row.per_sample_s}, {"ratio_to_floor", row.ratio_to_floor}});
    table.push_back({row.method, Fmt("%.3f", row.per_sample_s * 1e6), Fmt("%.2f", row.ratio_to_floor)});
  }
  suite.sections["floor"] = {
      {"samples", r.samples}, {"path_blocks", r.path_blocks}, {"passes", r.passes}, {"rows", rows}};
  suite.report.Heading(1, "Jacobian cost per sample (seed-1 Exp 1)");
  suite.report.Paragraph(std::to_string(r.samples) + " samples, " + std::to_string(r.path_blocks) +
                         " path blocks; one residual + Jacobian evaluation, median of " + std::to_string(r.passes) +
                         " interleaved passes.");
  suite.report.Table({"method", "per sample [µs]", "ratio to the floor"}, table);
  const double engine = r.rows.at(1).ratio_to_floor;
  suite.targets.push_back({"engine Jacobian / analytic floor", "≤ 3×", Fmt("%.2f×", engine), engine <= 3});
}

// ---------------------------------------------------------------- settings
calib::BenchReport g_settings;  // the fastest setting is reused by the peer
bool g_have_settings = false;

void Settings(Suite& suite, const fs::path& dir, calib::Reporter& reporter) {
  const calib::CalibrationProblem p = LoadExample("examples/seed1/exp1.json");
  calib::BenchOptions o = calib::ReadBenchOptions(p, nullptr, "exp1.json", "bench");
  if (FLAGS_quick) o.repeats = 1;
  g_settings = calib::RunSettingsBench(p, o, reporter);
  g_have_settings = true;
  fs::create_directories(dir / "settings");
  calib::WriteBenchOutputs(g_settings, dir / "settings", true);
  suite.sections["settings"] = calib::ToJson(g_settings);
  const calib::BenchResult& ref = g_settings.results[0];
  const calib::BenchResult* best =
      g_settings.fastest_agreeing >= 0 ? &g_settings.results[g_settings.fastest_agreeing] : nullptr;
  const calib::BenchResult* numeric = nullptr;
  for (const calib::BenchResult& r : g_settings.results) {
    if (r.setting.derivatives == calib::Derivatives::kNumeric) numeric = &r;
  }
  suite.report.Heading(1, "Solver settings on seed-1 Exp 1 (calib bench)");
  suite.report.Paragraph(std::string("Full table: settings/bench.md. Reference (the job's own settings): ") +
                         calib::LinearSolverNames().Name(ref.setting.linear_solver) + ", " +
                         calib::TrustRegionNames().Name(ref.setting.trust_region) + ", median " +
                         Fmt("%.3f", ref.median_s * 1e3) + " ms, " + std::to_string(ref.iterations) + " iterations.");
  std::vector<std::vector<std::string>> rows;
  for (const calib::BenchResult& r : g_settings.results) {
    rows.push_back({r.setting.name,
                    r.error.empty() ? Range(r.times_s, 1e3, "%.2f") : "refused",
                    std::to_string(r.iterations),
                    Fmt("%.10g", r.final_cost),
                    r.agrees ? "yes" : "no"});
  }
  suite.report.Table({"setting", "median (min–max) [ms]", "iterations", "final cost", "agrees"}, rows);
  suite.report.Image("bench_chart", "settings/plots/bench.svg", "solve time per setting");
  // The floor inside Ceres: what the best setting could reach with the
  // hand-derived Jacobian in place of the engine's.
  const int floor_repeats = FLAGS_quick ? 1 : 15;
  const calib::bench::FloorSolve f1 = calib::bench::SolveWithFloor(p, floor_repeats, 1);
  const calib::bench::FloorSolve f2 = calib::bench::SolveWithFloor(p, floor_repeats, 2);
  suite.sections["settings_floor_solve"] = {{"threads_1_s", f1.times_s},
                                            {"threads_2_s", f2.times_s},
                                            {"final_cost", f1.final_cost},
                                            {"iterations", f1.iterations},
                                            {"residual_s", f1.residual_s},
                                            {"jacobian_s", f1.jacobian_s},
                                            {"linear_solver_s", f1.linear_solver_s}};
  suite.report.Paragraph(
      "The floor inside a solve: the same residuals with the hand-derived analytic DH Jacobian as Ceres' cost "
      "function (DENSE_NORMAL_CHOLESKY, LM): " +
      Range(f1.times_s, 1e3, "%.2f") + " ms on 1 thread, " + Range(f2.times_s, 1e3, "%.2f") + " ms on 2 threads, " +
      std::to_string(f1.iterations) + " iterations, final cost " + Fmt("%.12g", f1.final_cost) +
      " (1 thread: residuals " + Fmt("%.2f", f1.residual_s * 1e3) +
      " ms, residuals + "
      "Jacobian " +
      Fmt("%.2f", f1.jacobian_s * 1e3) + " ms, linear solves " + Fmt("%.2f", f1.linear_solver_s * 1e3) + " ms).");
  if (best) {
    suite.targets.push_back({"Exp 1 solve, best agreeing setting (" + best->setting.name + ")",
                             "≤ 2 ms median",
                             Fmt("%.2f ms", best->median_s * 1e3),
                             best->median_s <= 2e-3});
    suite.targets.push_back(
        {"(for scale) Exp 1 solve with the analytic floor Jacobian in Ceres, 1 / 2 threads",
         "-",
         Fmt("%.2f ms", Median(f1.times_s) * 1e3) + " / " + Fmt("%.2f ms", Median(f2.times_s) * 1e3),
         true});
  }
  if (best && numeric && numeric->converged) {
    const double ratio = numeric->median_s / best->median_s;
    suite.targets.push_back(
        {"numeric-difference baseline / best setting",
         "≥ 100×, same final cost (1e-9)",
         Fmt("%.1f×", ratio) + ", cost difference " + Fmt("%.1e", numeric->cost_relative_difference),
         ratio >= 100 && numeric->cost_relative_difference <= 1e-9});
  }
}

// ---------------------------------------------------------------- peer
bool PythonHasScipy() {
  const calib::bench::ProcessResult r = calib::bench::RunProcess({FLAGS_python, "-c", "import numpy, scipy"});
  return r.exit_code == 0;
}

void Peer(Suite& suite, const fs::path& dir, calib::Reporter& reporter) {
  if (!PythonHasScipy()) {
    suite.notes.push_back("peer: " + FLAGS_python +
                          " cannot import numpy and scipy (Debian: python3-numpy python3-scipy)");
    return;
  }
  calib::CalibrationProblem p = LoadExample("examples/seed1/exp1.json");
  const fs::path problem_file = dir / "peer" / "problem.json";
  fs::create_directories(problem_file.parent_path());
  calib::WriteTextFile(problem_file, calib::bench::ExportForPeer(p).dump() + "\n");
  const std::string script = kSource + "/bench/peers/numpy_peer.py";
  // The peer's analytic Jacobian against its own differences (a check of the peer).
  const calib::bench::ProcessResult check =
      calib::bench::RunProcess({FLAGS_python, script, problem_file.string(), "--check", "--methods", "analytic"});
  if (check.exit_code != 0)
    throw std::runtime_error("numpy_peer.py --check failed (exit " + std::to_string(check.exit_code) + ")");
  const json checked = json::parse(check.output);

  calib::BenchSetting setting = calib::ReferenceSetting(p);
  if (g_have_settings && g_settings.fastest_agreeing >= 0)
    setting = g_settings.results[g_settings.fastest_agreeing].setting;
  calib::BenchOptions o;
  o.repeats = 1;
  o.warmup = 1;
  o.settings = {setting};
  std::vector<double> engine, fd, analytic;
  double engine_cost = 0, fd_cost = 0, analytic_cost = 0;
  int fd_nfev = 0, analytic_nfev = 0, analytic_njev = 0, engine_iterations = 0;
  const int rounds = FLAGS_quick ? 1 : 5;
  for (int k = 0; k < rounds; ++k) {
    reporter.Progress("peer round " + std::to_string(k + 1) + "/" + std::to_string(rounds));
    const calib::BenchReport e = calib::RunSettingsBench(p, o, calib::SilentReporter());
    engine.push_back(e.results[0].median_s);
    engine_cost = e.results[0].final_cost;
    engine_iterations = e.results[0].iterations;
    const calib::bench::ProcessResult py = calib::bench::RunProcess({FLAGS_python, script, problem_file.string()});
    if (py.exit_code != 0) throw std::runtime_error("numpy_peer.py failed (exit " + std::to_string(py.exit_code) + ")");
    const json j = json::parse(py.output);
    fd.push_back(j["fd"]["solve_s"]);
    analytic.push_back(j["analytic"]["solve_s"]);
    fd_cost = j["fd"]["cost"];
    analytic_cost = j["analytic"]["cost"];
    fd_nfev = j["fd"]["nfev"];
    analytic_nfev = j["analytic"]["nfev"];
    analytic_njev = j["analytic"]["njev"];
  }
  auto rel = [&](double c) { return std::abs(c - engine_cost) / engine_cost; };
  suite.sections["peer"] = {{"engine_setting", calib::ToJson(setting)},
                            {"engine_s", engine},
                            {"engine_final_cost", engine_cost},
                            {"engine_iterations", engine_iterations},
                            {"scipy_fd_s", fd},
                            {"scipy_fd_final_cost", fd_cost},
                            {"scipy_fd_nfev", fd_nfev},
                            {"scipy_analytic_s", analytic},
                            {"scipy_analytic_final_cost", analytic_cost},
                            {"scipy_analytic_nfev", analytic_nfev},
                            {"scipy_analytic_njev", analytic_njev},
                            {"peer_jacobian_check", checked}};
  suite.report.Heading(1, "Peer: numpy + scipy.optimize.least_squares (same problem, interleaved)");
  suite.report.Paragraph(
      "bench/peers/numpy_peer.py: vectorized numpy DH kinematics, scipy's LM (method='lm', x_scale='jac', the job's "
      "tolerances), with finite differences and with a hand-written analytic Jacobian (checked against differences: "
      "max |ΔJ| " +
      Fmt("%.1e", checked.value("jacobian_max_abs_difference", 0.0)) + " of max |J| " +
      Fmt("%.1e", checked.value("jacobian_max_abs", 0.0)) +
      "). Times: the solve alone (Ceres' total time; "
      "perf_counter around least_squares), median (min–max) of " +
      std::to_string(rounds) + " interleaved rounds.");
  suite.report.Table({"solver", "time [ms]", "evaluations", "final cost", "relative cost difference to the engine"},
                     {{"engine (" + setting.name + ")",
                       Range(engine, 1e3, "%.2f"),
                       std::to_string(engine_iterations) + " iterations",
                       Fmt("%.12g", engine_cost),
                       "0"},
                      {"scipy LM, finite differences",
                       Range(fd, 1e3, "%.1f"),
                       std::to_string(fd_nfev) + " fev",
                       Fmt("%.12g", fd_cost),
                       Fmt("%.1e", rel(fd_cost))},
                      {"scipy LM, numpy analytic Jacobian",
                       Range(analytic, 1e3, "%.1f"),
                       std::to_string(analytic_nfev) + " fev, " + std::to_string(analytic_njev) + " jev",
                       Fmt("%.12g", analytic_cost),
                       Fmt("%.1e", rel(analytic_cost))}});
  const double over_fd = Median(fd) / Median(engine), over_analytic = Median(analytic) / Median(engine);
  suite.targets.push_back({"scipy (finite differences) / engine",
                           "≥ 50×, same final cost",
                           Fmt("%.0f×", over_fd) + ", cost difference " + Fmt("%.1e", rel(fd_cost)),
                           over_fd >= 50 && rel(fd_cost) <= 1e-6});
  suite.targets.push_back({"scipy (numpy analytic Jacobian) / engine",
                           "≥ 50×, same final cost",
                           Fmt("%.0f×", over_analytic) + ", cost difference " + Fmt("%.1e", rel(analytic_cost)),
                           over_analytic >= 50 && rel(analytic_cost) <= 1e-6});
}

// ---------------------------------------------------------------- ipopt
void Ipopt(Suite& suite, const fs::path& dir, calib::Reporter& reporter) {
#ifdef CALIB_IPOPT_PEER
  calib::CalibrationProblem p = LoadExample("examples/seed1/exp1.json");
  std::vector<double> ipopt, ceres_times;
  json last;
  const int rounds = FLAGS_quick ? 1 : 5;
  calib::BenchOptions o;
  o.repeats = 1;
  o.settings = {calib::ReferenceSetting(p)};
  if (g_have_settings && g_settings.fastest_agreeing >= 0)
    o.settings = {g_settings.results[g_settings.fastest_agreeing].setting};
  double ceres_cost = 0;
  for (int k = 0; k < rounds; ++k) {
    reporter.Progress("ipopt round " + std::to_string(k + 1) + "/" + std::to_string(rounds));
    const calib::BenchReport e = calib::RunSettingsBench(p, o, calib::SilentReporter());
    ceres_times.push_back(e.results[0].median_s);
    ceres_cost = e.results[0].final_cost;
    const calib::bench::ProcessResult r =
        calib::bench::RunProcess({CALIB_IPOPT_PEER, "--job", kSource + "/examples/seed1/exp1.json"});
    if (r.exit_code != 0) throw std::runtime_error("ipopt_peer failed (exit " + std::to_string(r.exit_code) + ")");
    last = json::parse(r.output);
    ipopt.push_back(last["solve_s"]);
  }
  const double cost = last["final_cost"];
  const double rel = std::abs(cost - ceres_cost) / ceres_cost;
  suite.sections["ipopt"] = {
      {"ipopt_s", ipopt}, {"ceres_s", ceres_times}, {"ceres_final_cost", ceres_cost}, {"ipopt", last}};
  suite.report.Heading(1, "IPOPT (the seed's solver) on the same problem");
  suite.report.Paragraph(
      "bench/ipopt_peer: min ½‖r(x)‖² as an unconstrained NLP in IPOPT, the engine's residuals and Jacobian "
      "(gradient Jᵀr, Gauss-Newton Hessian JᵀJ); time of IpoptApplication::OptimizeTNLP, median (min–max) of " +
      std::to_string(rounds) + " interleaved rounds.");
  suite.report.Table(
      {"solver", "time [ms]", "iterations", "final cost", "relative cost difference"},
      {{"Ceres (" + o.settings[0].name + ")", Range(ceres_times, 1e3, "%.2f"), "", Fmt("%.12g", ceres_cost), "0"},
       {"IPOPT " + last.value("version", std::string()),
        Range(ipopt, 1e3, "%.1f"),
        std::to_string(last.value("iterations", 0)),
        Fmt("%.12g", cost),
        Fmt("%.1e", rel)}});
  suite.targets.push_back({"IPOPT / Ceres (reported, no target)",
                           "-",
                           Fmt("%.1f×", Median(ipopt) / Median(ceres_times)) + ", cost difference " + Fmt("%.1e", rel),
                           true});
  (void)dir;
#else
  (void)dir;
  (void)reporter;
  suite.notes.push_back("ipopt: bench/ipopt_peer not built (Debian: coinor-libipopt-dev, found by pkg-config)");
#endif
}

// ---------------------------------------------------------------- scaling
// Least-squares slope of log(y) against log(x).
double LogSlope(const std::vector<double>& x, const std::vector<double>& y) {
  double mx = 0, my = 0;
  const int n = static_cast<int>(x.size());
  for (int i = 0; i < n; ++i) {
    mx += std::log(x[i]) / n;
    my += std::log(y[i]) / n;
  }
  double sxy = 0, sxx = 0;
  for (int i = 0; i < n; ++i) {
    sxy += (std::log(x[i]) - mx) * (std::log(y[i]) - my);
    sxx += (std::log(x[i]) - mx) * (std::log(x[i]) - mx);
  }
  return sxx > 0 ? sxy / sxx : 0;
}

void Scaling(Suite& suite, const fs::path& dir, calib::Reporter& reporter) {
  const std::vector<int> sizes =
      FLAGS_quick ? std::vector<int>{300, 1000} : std::vector<int>{300, 1000, 3000, 10000, 30000, 100000};
  json cases = json::array();
  std::vector<std::vector<std::string>> rows;
  std::vector<calib::svg::Line> time_lines, memory_lines, per_sample_lines;
  double worst_slope = 0;
  std::string slopes;
  for (const std::string& set : calib::bench::ScalingSets()) {
    calib::svg::Line t{set, {}, {}}, m{set, {}, {}}, per{set, {}, {}};
    std::vector<double> xs, ys;
    for (int n : sizes) {
      reporter.Progress("scaling " + set + " " + std::to_string(n) + " samples");
      const calib::bench::ProcessResult r =
          calib::bench::RunProcess({SelfPath(), "--scaling_case=" + set + ":" + std::to_string(n)});
      if (r.exit_code != 0) throw std::runtime_error("scaling case " + set + ":" + std::to_string(n) + " failed");
      calib::bench::ScalingResult c = calib::bench::ScalingResultFromJson(json::parse(r.output));
      c.peak_rss_kb = r.peak_rss_kb;
      c.process_s = r.wall_s;
      cases.push_back(calib::bench::ToJson(c));
      const double per_iteration = c.solve_s / std::max(1, c.jacobian_evaluations);
      rows.push_back({set,
                      std::to_string(c.samples),
                      std::to_string(c.parameters),
                      std::to_string(c.iterations),
                      Fmt("%.4f", c.build_s),
                      Fmt("%.4f", c.solve_s),
                      Fmt("%.2f", per_iteration / c.samples * 1e6),
                      Fmt("%.1f", c.peak_rss_kb / 1024.0),
                      Fmt("%.3f", c.rms_error_before_m * 1e3),
                      Fmt("%.4f", c.rms_error_after_m * 1e3),
                      c.termination});
      t.x.push_back(c.samples);
      t.y.push_back(c.solve_s);
      m.x.push_back(c.samples);
      m.y.push_back(c.peak_rss_kb / 1024.0);
      per.x.push_back(c.samples);
      per.y.push_back(per_iteration / c.samples * 1e6);
      if (c.samples >= 3000 || FLAGS_quick) {
        xs.push_back(c.samples);
        ys.push_back(per_iteration);  // per Jacobian evaluation: iteration counts differ between sizes
      }
    }
    const double slope = LogSlope(xs, ys);
    worst_slope = std::max(worst_slope, slope);
    slopes += (slopes.empty() ? "" : ", ") + set + " " + Fmt("%.2f", slope);
    time_lines.push_back(t);
    memory_lines.push_back(m);
    per_sample_lines.push_back(per);
  }
  fs::create_directories(dir / "plots");
  calib::WriteTextFile(
      dir / "plots" / "scaling_time.svg",
      calib::svg::Lines("Solve time against samples", "samples", "Ceres total time [s]", time_lines, true, true));
  calib::WriteTextFile(
      dir / "plots" / "scaling_per_sample.svg",
      calib::svg::Lines("Time per sample and Jacobian evaluation", "samples", "µs", per_sample_lines, true, true));
  calib::WriteTextFile(
      dir / "plots" / "scaling_memory.svg",
      calib::svg::Lines("Peak resident memory against samples", "samples", "MiB", memory_lines, true, true));
  suite.sections["scaling"] = {{"cases", cases}, {"slope_per_evaluation_vs_samples", slopes}};
  suite.report.Heading(1, "Scaling: samples and parameters");
  suite.report.Paragraph(
      "Simulated iCub position data (fingertips seen by a tracker, σ 0.1 mm) at random configurations of a true robot "
      "whose free joints differ from nominal by up to 2 mm / 1° per DH value; one arm (r_index_tip, 7 joints), both "
      "arms (both index tips, 14), upper body (arms and torso, 18). Each case in a process "
      "of its own (peak resident memory from wait4); DENSE_NORMAL_CHOLESKY, LM. Time per sample and Jacobian "
      "evaluation: Ceres' total time / Jacobian evaluations / samples. Log-log slope of time per evaluation against "
      "samples (from 3000 on): " +
      slopes + ".");
  suite.report.Table({"set",
                      "samples",
                      "parameters",
                      "iterations",
                      "build [s]",
                      "solve [s]",
                      "per sample and evaluation [µs]",
                      "peak memory [MiB]",
                      "held-out rms before [mm]",
                      "after [mm]",
                      "termination"},
                     rows);
  suite.report.Image("scaling_time", "plots/scaling_time.svg", "solve time against samples");
  suite.report.Image("scaling_per_sample", "plots/scaling_per_sample.svg", "time per sample and evaluation");
  suite.report.Image("scaling_memory", "plots/scaling_memory.svg", "peak memory against samples");
  suite.targets.push_back({"cost linear in samples (log-log slope of time per evaluation)",
                           "≤ 1.15",
                           Fmt("%.2f", worst_slope) + " (worst set)",
                           worst_slope <= 1.15});
}

// ---------------------------------------------------------------- monte carlo
void MonteCarlo(Suite& suite, calib::Reporter& reporter) {
  const calib::CalibrationProblem p = LoadExample("examples/seed1/exp1.json");
  calib::MonteCarloOptions o;
  o.draws = FLAGS_quick ? 10 : 200;
  json rows = json::array();
  std::vector<std::vector<std::string>> table;
  double nees[2] = {0, 0}, seconds[2] = {0, 0};
  for (int threads : {1, 2}) {
    o.threads = threads;
    reporter.Progress("monte carlo: " + std::to_string(o.draws) + " draws on " + std::to_string(threads) +
                      " thread(s)");
    const auto start = std::chrono::steady_clock::now();
    const calib::MonteCarloResult r = calib::RunMonteCarlo(p, o, calib::SilentReporter());
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    nees[threads - 1] = r.nees;
    seconds[threads - 1] = s;
    rows.push_back({{"threads", threads}, {"seconds", s}, {"nees", r.nees}, {"converged", r.converged}});
    table.push_back({std::to_string(threads), Fmt("%.2f", s), Fmt("%.6f", r.nees), std::to_string(r.converged)});
  }
  suite.sections["monte_carlo"] = {{"draws", o.draws}, {"runs", rows}};
  suite.report.Heading(1, "Monte Carlo (Cramér-Rao study of Exp 1)");
  suite.report.Table({"threads", "wall [s]", "NEES", "converged draws"}, table);
  suite.targets.push_back({std::to_string(o.draws) + " Monte Carlo draws, 2 threads",
                           "≤ 5 s, same NEES as 1 thread",
                           Fmt("%.2f s", seconds[1]) + " (1 thread " + Fmt("%.2f s", seconds[0]) + ")",
                           seconds[1] <= 5 && nees[0] == nees[1]});
}

// ---------------------------------------------------------------- run
void WholeRun(Suite& suite, const fs::path& dir, calib::Reporter& reporter) {
  const int rounds = FLAGS_quick ? 1 : 5;
  std::vector<double> with_plots, without;
  for (int k = 0; k < rounds; ++k) {
    reporter.Progress("calib run exp1, round " + std::to_string(k + 1) + "/" + std::to_string(rounds));
    for (bool plots : {true, false}) {
      const fs::path out = dir / "runs" / ((plots ? "plots_" : "noplots_") + std::to_string(k));
      std::vector<std::string> argv = {
          CALIB_BINARY, "run", kSource + "/examples/seed1/exp1.json", "--out", out.string(), "--quiet"};
      if (!plots) argv.push_back("--noplots");
      const calib::bench::ProcessResult r = calib::bench::RunProcess(argv);
      if (r.exit_code != 0) throw std::runtime_error("calib run failed (exit " + std::to_string(r.exit_code) + ")");
      (plots ? with_plots : without).push_back(r.wall_s);
    }
  }
  fs::remove_all(dir / "runs");  // made by this suite, in its own temporary
  suite.sections["run"] = {{"with_plots_s", with_plots}, {"without_plots_s", without}};
  suite.report.Heading(1, "The whole calib run of Exp 1");
  suite.report.Paragraph(
      "Wall time of the process: load, solve, analysis, result.json, report.md/html; median (min–max) of " +
      std::to_string(rounds) + " interleaved runs.");
  suite.report.Table(
      {"plots", "wall [s]"},
      {{"yes (SVG, drawn in-process)", Range(with_plots, 1, "%.3f")}, {"no (--noplots)", Range(without, 1, "%.3f")}});
  suite.targets.push_back({"calib run exp1, report and plots",
                           "plots do not dominate (≤ 1.5× without)",
                           Fmt("%.3f s", Median(with_plots)) + " vs " + Fmt("%.3f s", Median(without)),
                           Median(with_plots) <= 1.5 * Median(without)});
}

// ---------------------------------------------------------------- tracker
// The laser-tracker scenario from the identity registration (the tracker
// stands 3 m away, the model does not know where), over several simulated
// setups: which trust region reaches the minimum (variance factor below
// kSuspectVarianceFactor), in how many iterations.
void Tracker(Suite& suite, const fs::path& dir, calib::Reporter& reporter) {
  const std::vector<int> seeds =
      FLAGS_quick ? std::vector<int>{1, 3} : std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  const std::vector<std::string> regions = {"levenberg_marquardt", "dogleg", "dogleg_subspace"};
  json example = calib::ReadJsonFile(kSource + "/examples/tracker/ur5_tracker.json");
  std::map<std::string, std::vector<double>> iterations, times;
  std::map<std::string, int> reached;
  std::vector<std::vector<std::string>> rows;
  json cases = json::array();
  for (int seed : seeds) {
    reporter.Progress("tracker setup " + std::to_string(seed));
    const fs::path data = dir / "tracker" / ("seed_" + std::to_string(seed));
    const calib::bench::ProcessResult sim = calib::bench::RunProcess({CALIB_BINARY,
                                                                      "simulate",
                                                                      "--scenario",
                                                                      "tracker",
                                                                      "--robot",
                                                                      kSource + "/models/robots/ur5_tracker.json",
                                                                      "--options",
                                                                      kSource + "/examples/tracker/scenario.json",
                                                                      "--seed",
                                                                      std::to_string(seed),
                                                                      "--out",
                                                                      data.string(),
                                                                      "--quiet"});
    if (sim.exit_code != 0) throw std::runtime_error("calib simulate --scenario tracker failed");
    json job = example;
    job["robot"] = kSource + "/models/robots/ur5_tracker.json";
    job["datasets"][0]["path"] = (data / "dataset.json").string();
    job["initial_guess"] = false;  // from the identity itself, not the registration the data guess
    calib::WriteJsonFile(data / "job.json", job);
    const calib::CalibrationProblem p = calib::LoadJob(data / "job.json", calib::SilentReporter());
    calib::BenchOptions o = calib::ReadBenchOptions(
        p,
        json{{"combine", "product"}, {"trust_region", regions}, {"repeats", FLAGS_quick ? 1 : 3}},
        "tracker",
        "bench");
    const calib::BenchReport r = calib::RunSettingsBench(p, o, calib::SilentReporter());
    std::map<std::string, std::string> cell;  // by trust region (the job's own comes first in the results)
    json c = {{"seed", seed}};
    for (const calib::BenchResult& b : r.results) {
      const int dof = r.num_residuals - r.num_parameters;
      const double vf = dof > 0 ? 2 * b.final_cost / dof : 0;
      const bool ok = b.converged && vf < calib::kSuspectVarianceFactor;
      const std::string tr = calib::TrustRegionNames().Name(b.setting.trust_region);
      reached[tr] += ok;
      if (ok) {
        iterations[tr].push_back(b.iterations);
        times[tr].push_back(b.median_s);
      }
      cell[tr] = std::to_string(b.iterations) + " it, " +
                 (ok            ? "minimum"
                  : b.converged ? "local minimum"
                                : b.termination) +
                 " (vf " + Fmt("%.3g", vf) + ")";
      c[tr] = {{"iterations", b.iterations},
               {"termination", b.termination},
               {"variance_factor", vf},
               {"reached_minimum", ok},
               {"median_s", b.median_s}};
    }
    std::vector<std::string> row = {std::to_string(seed)};
    for (const std::string& tr : regions) row.push_back(cell[tr]);
    rows.push_back(row);
    cases.push_back(c);
  }
  std::vector<std::vector<std::string>> summary;
  for (const std::string& tr : regions) {
    summary.push_back({tr,
                       std::to_string(reached[tr]) + " of " + std::to_string(seeds.size()),
                       iterations[tr].empty() ? "-" : Fmt("%.0f", Median(iterations[tr])),
                       Range(times[tr], 1e3, "%.2f")});
  }
  suite.sections["tracker"] = {{"cases", cases}};
  suite.report.Heading(1, "Simulated laser tracker from an unknown registration: trust region");
  suite.report.Paragraph(
      "calib simulate --scenario tracker (UR5, tracker 3 m away facing the work, the model's tracker frame at the "
      "identity, reflector offset 1 cm off, σ 15 µm + 6 µm/m, 150 poses in a box in front of the robot; "
      "examples/tracker/scenario.json) for each seed; the job examples/tracker/ur5_tracker.json solved with each trust "
      "region (max_iterations 1000) from the identity registration (\"initial_guess\": false; with the guess the "
      "start is millimetres off). Reached the minimum: converged with a variance factor below " +
      Fmt("%.0f", calib::kSuspectVarianceFactor) +
      " (the others end in a local minimum with residuals thousands of σ).");
  suite.report.Table(
      {"trust region", "reached the minimum", "median iterations (when reached)", "median (min–max) time [ms]"},
      summary);
  suite.report.Table({"seed", "levenberg_marquardt", "dogleg", "dogleg_subspace"}, rows);
  suite.targets.push_back({"tracker from the identity registration: dogleg reaches the minimum at least as often as LM",
                           "(solver defaults)",
                           "LM " + std::to_string(reached["levenberg_marquardt"]) + ", dogleg " +
                               std::to_string(reached["dogleg"]) + " of " + std::to_string(seeds.size()),
                           reached["dogleg"] >= reached["levenberg_marquardt"]});
}

void WriteSuite(Suite& suite, const fs::path& dir) {
  std::vector<std::vector<std::string>> rows;
  json targets = json::array();
  for (const Target& t : suite.targets) {
    rows.push_back({t.name, t.target, t.measured, t.met ? "yes" : "**no**"});
    targets.push_back({{"name", t.name}, {"target", t.target}, {"measured", t.measured}, {"met", t.met}});
  }
  calib::Report head("Bench suite");
  char host[256] = "";
  gethostname(host, sizeof host - 1);
  head.Paragraph(std::string(FLAGS_quick ? "Quick mode (small sizes, single repeats: figures not to quote). " : "") +
                 "Host " + host + ", " + std::to_string(std::thread::hardware_concurrency()) +
                 " hardware threads; every figure from this one run.");
  head.Heading(1, "Targets");
  head.Table({"target", "wanted", "measured", "met"}, rows);
  if (!suite.notes.empty()) {
    head.Heading(1, "Skipped");
    head.List(suite.notes);
  }
  const json out = {{"quick", FLAGS_quick},
                    {"hardware_threads", std::thread::hardware_concurrency()},
                    {"targets", targets},
                    {"skipped", suite.notes},
                    {"sections", suite.sections}};
  calib::WriteJsonFile(dir / "suite.json", out);
  const std::string targets_md = head.Markdown();
  head.Append(suite.report);  // the targets first, then the sections in the order they ran
  calib::WriteTextFile(dir / "suite.md", head.Markdown());
  calib::WriteTextFile(dir / "suite.html", head.Html(dir));
  std::printf("\n%s", targets_md.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  calib::bench::StartProgram(
      &argc, &argv, "bench_suite --out DIR [--sections ...] [--quick]: the speed figures of issue 9 in one run");
  try {
    if (!FLAGS_scaling_case.empty()) {
      const size_t colon = FLAGS_scaling_case.find(':');
      if (colon == std::string::npos) throw calib::InputError("--scaling_case: expected SET:SAMPLES");
      const calib::bench::ScalingResult r = calib::bench::RunScalingCase(
          FLAGS_scaling_case.substr(0, colon), std::stoi(FLAGS_scaling_case.substr(colon + 1)), kSource);
      std::printf("%s\n", calib::bench::ToJson(r).dump().c_str());
      return 0;
    }
    if (FLAGS_out.empty()) {
      std::fprintf(stderr, "usage: bench_suite --out DIR [--sections %s] [--quick]\n", FLAGS_sections.c_str());
      return 2;
    }
    std::set<std::string> wanted;
    std::stringstream list(FLAGS_sections);
    const std::set<std::string> known = {
        "floor", "settings", "peer", "ipopt", "scaling", "monte_carlo", "run", "tracker"};
    for (std::string s; std::getline(list, s, ',');) {
      if (!known.count(s)) throw calib::InputError("--sections: unknown section '" + s + "'");
      wanted.insert(s);
    }
    ProgressReporter reporter;
    calib::OutputFolder out(FLAGS_out, "bench-suite");
    Suite suite;
    out.Write([&](const fs::path& dir) {
      const std::vector<std::pair<std::string, std::function<void()>>> sections = {
          {"floor", [&] { Floor(suite); }},
          {"settings", [&] { Settings(suite, dir, reporter); }},
          {"peer", [&] { Peer(suite, dir, reporter); }},
          {"ipopt", [&] { Ipopt(suite, dir, reporter); }},
          {"scaling", [&] { Scaling(suite, dir, reporter); }},
          {"monte_carlo", [&] { MonteCarlo(suite, reporter); }},
          {"run", [&] { WholeRun(suite, dir, reporter); }},
          {"tracker", [&] { Tracker(suite, dir, reporter); }},
      };
      for (const auto& [name, run] : sections) {
        if (!wanted.count(name)) continue;
        reporter.Progress("== " + name);
        const auto start = std::chrono::steady_clock::now();
        run();
        reporter.Progress(
            "== " + name + " done in " +
            Fmt("%.1f s", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()));
      }
      WriteSuite(suite, dir);
    });
    for (const std::string& n : out.notes()) std::fprintf(stderr, "%s\n", n.c_str());
    std::printf("wrote %s/{suite.md,suite.json,suite.html}\n", out.path().c_str());
  } catch (const calib::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
