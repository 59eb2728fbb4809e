#include "qtune/solvers/nlopt_solver.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlopt.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "qtune/core/error.h"

namespace qtune::solvers {

namespace {

struct AlgorithmInfo {
  NloptAlgorithm algorithm;
  const char* name;  // qtune name
  nlopt_algorithm nlopt;
  bool global;
  const char* description;  // the header's table, one line
};

// Globals first; the order of NloptAlgorithmNames().
constexpr std::array<AlgorithmInfo, 10> kAlgorithms = {{
    {NloptAlgorithm::kCrs2, "crs2", NLOPT_GN_CRS2_LM, true, "controlled random search with local mutation"},
    {NloptAlgorithm::kIsres, "isres", NLOPT_GN_ISRES, true, "improved stochastic ranking evolution strategy"},
    {NloptAlgorithm::kEsch, "esch", NLOPT_GN_ESCH, true, "evolutionary algorithm (da Silva Santos et al.)"},
    {NloptAlgorithm::kDirectL, "direct-l", NLOPT_GN_DIRECT_L, true, "locally biased DIRECT (deterministic)"},
    {NloptAlgorithm::kMlsl, "mlsl", NLOPT_G_MLSL_LDS, true, "multi-level single linkage, Sobol points, BOBYQA"},
    {NloptAlgorithm::kBobyqa, "bobyqa", NLOPT_LN_BOBYQA, false, "BOBYQA quadratic trust region (Powell)"},
    {NloptAlgorithm::kSbplx, "sbplx", NLOPT_LN_SBPLX, false, "subplex, Nelder-Mead on subspaces (Rowan)"},
    {NloptAlgorithm::kNelderMead, "neldermead", NLOPT_LN_NELDERMEAD, false, "Nelder-Mead simplex"},
    {NloptAlgorithm::kCobyla, "cobyla", NLOPT_LN_COBYLA, false, "COBYLA linear trust region (Powell)"},
    {NloptAlgorithm::kPraxis, "praxis", NLOPT_LN_PRAXIS, false, "principal-axis method (Brent)"},
}};

const AlgorithmInfo& Info(NloptAlgorithm a) {
  for (const AlgorithmInfo& info : kAlgorithms) {
    if (info.algorithm == a) return info;
  }
  throw InvalidInput(fmt::format("NloptAlgorithm: invalid value {}", static_cast<int>(a)));
}

constexpr long kPraxisMaxevalFactor = 10;

std::string NloptIdentifier(nlopt_algorithm a) {
  return std::string("NLOPT_") + nlopt_algorithm_to_string(a);
}

// NLopt's generator state may be process-global (see the header); every run holds this from nlopt_srand to
// the end of nlopt_optimize. Recursive: a nested run on the same thread must not deadlock.
std::recursive_mutex& NloptMutex() {
  static std::recursive_mutex mutex;
  return mutex;
}

struct OptDeleter {
  void operator()(nlopt_opt opt) const { nlopt_destroy(opt); }
};
using OptPtr = std::unique_ptr<std::remove_pointer_t<nlopt_opt>, OptDeleter>;

OptPtr Create(nlopt_algorithm a, unsigned n) {
  OptPtr opt(nlopt_create(a, n));
  if (!opt) throw std::runtime_error(fmt::format("nlopt_create({}, {}) failed", NloptIdentifier(a), n));
  return opt;
}

// A setter failing is a bug here (the arguments were validated) or an allocation failure: not a numerical
// outcome.
void Check(nlopt_result r, nlopt_opt opt, const char* call) {
  if (r >= NLOPT_SUCCESS) return;
  const char* msg = nlopt_get_errmsg(opt);
  throw std::runtime_error(
      fmt::format("{} failed: {}{}{}", call, nlopt_result_to_string(r), msg ? ": " : "", msg ? msg : ""));
}

// What the objective shares with DoSolve. Lives on DoSolve's stack for the duration of nlopt_optimize.
struct CallbackState {
  opt::Evaluator* evaluator = nullptr;
  nlopt_opt opt = nullptr;   // the outer optimizer: nlopt_force_stop on it reaches MLSL's local search too
  opt::Vector x;             // scratch, preallocated: no allocation in the callback
  std::exception_ptr error;  // the first exception thrown by an evaluation
  bool stopped = false;      // set once: no more evaluations, whatever NLopt asks
  bool exhausted = false;    // the Evaluator refused (budget, stage limit or time limit)

  // What NLopt gets once stopped: the best cost so far, or the problem's failure penalty (finite) if there
  // is none. NLopt only needs a finite number here; it stops at its next check.
  double StopValue() const {
    return evaluator->has_best() ? evaluator->best().cost : evaluator->problem().FailurePenalty();
  }
};

// NLopt's objective. No exception may leave it (docs/architecture.md "Errors"): NLopt's frames are C.
double Objective(unsigned n, const double* x, double* grad, void* data) noexcept {
  auto* s = static_cast<CallbackState*>(data);
  (void)grad;  // derivative-free algorithms only: NLopt passes NULL
  if (s->stopped) return s->StopValue();
  try {
    s->x = Eigen::Map<const opt::Vector>(x, static_cast<Eigen::Index>(n));
    const std::optional<opt::Evaluation> e = s->evaluator->Evaluate(s->x);
    if (e) return e->cost;
    s->exhausted = true;
  } catch (...) {
    s->error = std::current_exception();
  }
  s->stopped = true;
  nlopt_force_stop(s->opt);
  return s->StopValue();
}

// NLopt's generator (MT19937) takes a 32-bit seed: fold the 64-bit SolveOptions::seed into it.
unsigned long NloptSeed(std::uint64_t seed) {
  return static_cast<unsigned long>((seed ^ (seed >> 32)) & 0xffffffffULL);
}

opt::Termination TerminationOf(nlopt_result r, const CallbackState& s) {
  switch (r) {
    case NLOPT_SUCCESS:
    case NLOPT_STOPVAL_REACHED:
    case NLOPT_FTOL_REACHED:
    case NLOPT_XTOL_REACHED:
      return opt::Termination::kConverged;
    case NLOPT_MAXEVAL_REACHED:
      return opt::Termination::kBudgetExhausted;
    case NLOPT_MAXTIME_REACHED:
      return opt::Termination::kTimeLimit;
    case NLOPT_FORCED_STOP:
      return s.exhausted ? opt::Termination::kBudgetExhausted : opt::Termination::kStopped;
    default:
      return opt::Termination::kStopped;  // FAILURE, INVALID_ARGS, OUT_OF_MEMORY, ROUNDOFF_LIMITED
  }
}

}  // namespace

void NloptOptions::Validate() const {
  if (!std::isfinite(initial_step_fraction) || initial_step_fraction <= 0.0 || initial_step_fraction >= 0.5)
    throw InvalidInput(
        fmt::format("nlopt initial_step_fraction: must be in (0, 0.5), got {}", initial_step_fraction));
  const std::pair<const char*, double> tolerances[] = {
      {"xtol_rel", xtol_rel}, {"ftol_rel", ftol_rel}, {"ftol_abs", ftol_abs}, {"xtol_abs", xtol_abs}};
  for (const auto& [field, value] : tolerances) {
    if (!std::isfinite(value) || value < 0.0)
      throw InvalidInput(fmt::format("nlopt {}: must be finite and >= 0, got {}", field, value));
  }
  if (mlsl_local != NloptAlgorithm::kBobyqa && mlsl_local != NloptAlgorithm::kSbplx)
    throw InvalidInput(
        fmt::format("nlopt mlsl_local: must be bobyqa or sbplx, got {}", static_cast<int>(mlsl_local)));
  if (!std::isfinite(mlsl_local_xtol_rel) || mlsl_local_xtol_rel <= 0.0)
    throw InvalidInput(
        fmt::format("nlopt mlsl_local_xtol_rel: must be finite and > 0, got {}", mlsl_local_xtol_rel));
  if (population < 0) throw InvalidInput(fmt::format("nlopt population: must be >= 0, got {}", population));
}

NloptAlgorithm ParseNloptAlgorithm(std::string_view name) {
  for (const AlgorithmInfo& info : kAlgorithms) {
    if (name == info.name) return info.algorithm;
  }
  throw InvalidInput(fmt::format("unknown NLopt algorithm '{}' (expected {})", name,
                                 fmt::join(NloptAlgorithmNames(), ", ")));
}

std::string NloptAlgorithmName(NloptAlgorithm algorithm) { return Info(algorithm).name; }

std::vector<std::string> NloptAlgorithmNames() {
  std::vector<std::string> names;
  for (const AlgorithmInfo& info : kAlgorithms) names.emplace_back(info.name);
  return names;
}

std::vector<NloptAlgorithmInfo> NloptAlgorithms() {
  std::vector<NloptAlgorithmInfo> out;
  for (const AlgorithmInfo& info : kAlgorithms) out.push_back({info.name, !info.global, info.description});
  return out;
}

std::unique_ptr<opt::Solver> MakeNloptSolver(std::string_view name) {
  return std::make_unique<NloptSolver>(name);
}

NloptSolver::NloptSolver(NloptAlgorithm algorithm, NloptOptions options)
    : algorithm_(algorithm), options_(std::move(options)) {
  Info(algorithm_);  // throws for a value outside the enum
  options_.Validate();
}

NloptSolver::NloptSolver(std::string_view name, NloptOptions options)
    : NloptSolver(ParseNloptAlgorithm(name), std::move(options)) {}

std::string NloptSolver::Name() const { return Info(algorithm_).name; }
bool NloptSolver::IsGlobal() const { return Info(algorithm_).global; }
std::string NloptSolver::NloptName() const { return NloptIdentifier(Info(algorithm_).nlopt); }

void NloptSolver::DoSolve(opt::Evaluator& evaluator, const opt::SolveOptions& options,
                          opt::SolveResult* result) const {
  const AlgorithmInfo& info = Info(algorithm_);
  const opt::Bounds& box = evaluator.bounds();
  const int n = box.size();
  const unsigned un = static_cast<unsigned>(n);
  // The population: the solver's own setting, else the run's for the population-based algorithms.
  const bool population_based = algorithm_ == NloptAlgorithm::kCrs2 || algorithm_ == NloptAlgorithm::kIsres ||
                                algorithm_ == NloptAlgorithm::kEsch;
  const int population = options_.population > 0 ? options_.population : population_based ? options.population : 0;
  if (algorithm_ == NloptAlgorithm::kCrs2 && population > 0 && population < n + 1)
    throw InvalidInput(fmt::format("population: crs2 needs at least n + 1 = {} points, got {}", n + 1, population));

  result->iterations = 0;
  if (evaluator.Exhausted()) {  // a shared budget already used up (or the time limit passed)
    result->message = fmt::format("nlopt {}: not started, no evaluations left", NloptName());
    return;
  }

  // The starting point (see the header).
  opt::Vector x0;
  if (!options.initial_points.empty()) {
    x0 = box.Project(options.initial_points.front());
  } else if (evaluator.has_best()) {
    x0 = box.Project(evaluator.best_x());
  } else {
    x0 = 0.5 * (box.lower + box.upper);
  }
  const opt::Vector step = options_.initial_step_fraction * (box.upper - box.lower);

  OptPtr nl = Create(info.nlopt, un);
  nlopt_opt o = nl.get();
  // Box bounds: lower < upper componentwise (Bounds::Validate), so NLopt never eliminates a fixed dimension
  // into an internal copy, and nlopt_force_stop on `o` reaches the running algorithm.
  Check(nlopt_set_lower_bounds(o, box.lower.data()), o, "nlopt_set_lower_bounds");
  Check(nlopt_set_upper_bounds(o, box.upper.data()), o, "nlopt_set_upper_bounds");
  // NLopt's maxeval: the evaluations left. PRAXIS alone gets kPraxisMaxevalFactor times that: NLopt's
  // bound wrapper answers its out-of-box trial points with +inf without calling the objective, yet counts
  // them, so maxeval = remaining would end the run short of the budget. The Evaluator still ends the run at
  // the budget exactly (forced stop); the cap only bounds the free out-of-box trials. NLopt's maxeval is an
  // int: budgets beyond INT_MAX / 10 evaluations are cut there.
  const long remaining = std::min<long>(evaluator.remaining(), INT_MAX / kPraxisMaxevalFactor);
  const long maxeval = algorithm_ == NloptAlgorithm::kPraxis ? kPraxisMaxevalFactor * remaining : remaining;
  Check(nlopt_set_maxeval(o, static_cast<int>(maxeval)), o, "nlopt_set_maxeval");
  if (population > 0) Check(nlopt_set_population(o, static_cast<unsigned>(population)), o, "nlopt_set_population");

  OptPtr local;  // MLSL's subsidiary; nlopt_set_local_optimizer copies it
  if (!info.global) {
    Check(nlopt_set_initial_step(o, step.data()), o, "nlopt_set_initial_step");
    Check(nlopt_set_xtol_rel(o, options_.xtol_rel), o, "nlopt_set_xtol_rel");
    Check(nlopt_set_ftol_rel(o, options_.ftol_rel), o, "nlopt_set_ftol_rel");
    Check(nlopt_set_ftol_abs(o, options_.ftol_abs), o, "nlopt_set_ftol_abs");
    Check(nlopt_set_xtol_abs1(o, options_.xtol_abs), o, "nlopt_set_xtol_abs1");
  } else if (algorithm_ == NloptAlgorithm::kMlsl) {
    local = Create(Info(options_.mlsl_local).nlopt, un);
    nlopt_opt l = local.get();
    Check(nlopt_set_initial_step(l, step.data()), l, "nlopt_set_initial_step (mlsl local)");
    Check(nlopt_set_xtol_rel(l, options_.mlsl_local_xtol_rel), l, "nlopt_set_xtol_rel (mlsl local)");
    Check(nlopt_set_local_optimizer(o, l), o, "nlopt_set_local_optimizer");
  }
  // Global algorithms: no tolerance is set, they run to the budget.

  CallbackState state;
  state.evaluator = &evaluator;
  state.opt = o;
  state.x.resize(n);
  Check(nlopt_set_min_objective(o, &Objective, &state), o, "nlopt_set_min_objective");

  const long used_before = evaluator.used();
  std::vector<double> x(x0.data(), x0.data() + n);
  double minf = 0.0;
  nlopt_result code;
  {
    std::lock_guard<std::recursive_mutex> lock(NloptMutex());
    nlopt_srand(NloptSeed(options.seed));
    code = nlopt_optimize(o, x.data(), &minf);
  }
  if (state.error) std::rethrow_exception(state.error);

  const long used = evaluator.used() - used_before;
  result->termination = TerminationOf(code, state);
  if (code == NLOPT_FORCED_STOP && state.exhausted) {
    result->message =
        fmt::format("nlopt {}: FORCED_STOP at the evaluation limit after {} evaluations", NloptName(), used);
  } else {
    result->message =
        fmt::format("nlopt {}: {} after {} evaluations", NloptName(), nlopt_result_to_string(code), used);
    if (code < NLOPT_SUCCESS) {
      const char* msg = nlopt_get_errmsg(o);
      if (msg && *msg) result->message += fmt::format(" ({})", msg);
    }
  }
  evaluator.ReportIteration(0, result->message);
  result->iterations = 1;
}

}  // namespace qtune::solvers
