// Derivative-free NLopt algorithms (NLopt 2.7, the C API) as qtune solvers.
//
//   qtune name   NLopt algorithm      kind    notes
//   crs2         NLOPT_GN_CRS2_LM     global  controlled random search with local mutation (random)
//   isres        NLOPT_GN_ISRES       global  improved stochastic ranking evolution strategy (random)
//   esch         NLOPT_GN_ESCH        global  evolutionary algorithm of da Silva Santos et al. (random)
//   direct-l     NLOPT_GN_DIRECT_L    global  locally biased DIRECT (deterministic)
//   mlsl         NLOPT_G_MLSL_LDS     global  multi-level single linkage on a Sobol sequence, with a local
//                                             BOBYQA (default) or SBPLX subsidiary (deterministic)
//   bobyqa       NLOPT_LN_BOBYQA      local   quadratic trust-region model (Powell)
//   sbplx        NLOPT_LN_SBPLX       local   subplex: Nelder-Mead on subspaces (Rowan)
//   neldermead   NLOPT_LN_NELDERMEAD  local   Nelder-Mead simplex with NLopt's bound handling
//   cobyla       NLOPT_LN_COBYLA      local   linear-approximation trust region (Powell)
//   praxis       NLOPT_LN_PRAXIS      local   principal-axis method (Brent; random)
//
// One run. The box is the problem's. The objective NLopt calls evaluates x through Evaluator::Evaluate (so
// every evaluation is counted, traced and within the budget) and returns its cost, which is finite for every
// EvalStatus. NLopt's maxeval is Evaluator::remaining() (the stage limit of a pipeline included); PRAXIS
// gets 10 times that, because NLopt answers PRAXIS's out-of-box trial points with +inf without calling the
// objective but counts them. Should NLopt ask for more than the Evaluator allows (or the time limit pass),
// the Evaluator refuses, the objective calls nlopt_force_stop and returns the best cost so far, and the run
// ends with the budget used exactly. NLopt evaluates one point at a time: there is no batch parallelism, and
// SolveOptions::threads has no effect.
//
// Starting point x0: SolveOptions::initial_points[0] if given (further initial points are not used: NLopt
// takes one starting point), else the Evaluator's best point if it has one (a pipeline's refiner continues
// from the global stage; NLopt evaluates that point once more, one evaluation of the budget), else the box
// centre; projected onto the box. The local algorithms start there; MLSL evaluates it first; CRS2, ISRES and
// ESCH put it in their initial population; DIRECT-L ignores it (it starts at the box centre).
// Initial steps (local algorithms and MLSL's local searches): NloptOptions::initial_step_fraction of the box
// width per component (default 0.1, so a simplex or trust region starts at a tenth of the box, well inside
// BOBYQA's limit of half the width).
//
// Stopping. Global algorithms run until the budget is used: their tolerances are off (NLopt's DIRECT may
// still end early with its own criteria). Local algorithms stop at the budget or when NLopt's relative x
// tolerance NloptOptions::xtol_rel (or the optional f / absolute x tolerances) is met; MLSL's local searches
// use mlsl_local_xtol_rel. NLopt's return code becomes a Termination, never an exception:
//   NLOPT_SUCCESS, STOPVAL_REACHED, FTOL_REACHED, XTOL_REACHED  -> kConverged
//   NLOPT_MAXEVAL_REACHED, or a forced stop at the budget        -> kBudgetExhausted (kTimeLimit if the time
//                                                                  limit stopped it; Solver::SolveOn decides)
//   NLOPT_MAXTIME_REACHED                                       -> kTimeLimit
//   NLOPT_FAILURE, INVALID_ARGS, OUT_OF_MEMORY, ROUNDOFF_LIMITED -> kStopped
// SolveResult::message names the NLopt code (e.g. "nlopt NLOPT_LN_BOBYQA: XTOL_REACHED after 87
// evaluations"), with NLopt's error message for a failure. The best point and cost are the Evaluator's
// (NLopt's own x and minf are not used). One run is one iteration: a single Evaluator::ReportIteration at the
// end with that message as the note; SolveResult::iterations = 1.
//
// Errors. An exception from the problem inside NLopt's callback never crosses NLopt's C frames: the objective
// catches it, stores it, calls nlopt_force_stop, and Solve rethrows it, the same object and type, after
// nlopt_optimize has returned (docs/architecture.md "Errors").
//
// Randomness and threads. NLopt draws from its own Mersenne Twister, seeded here with nlopt_srand before
// each run from SolveOptions::seed folded to the 32 bits that generator takes:
// (seed ^ (seed >> 32)) mod 2^32.
// Its state is one process-global generator unless NLopt was built with thread-local storage (Debian's
// 2.7.1 was: a TLS segment of the generator's size), so NLopt runs are deterministic per seed only when one
// NLopt run at a time draws from it. Every NloptSolver run, from nlopt_srand to the end of nlopt_optimize,
// therefore holds one static process-wide mutex: concurrent NLopt solves in one process are serialized
// (whatever the build), and each is deterministic per seed (same seed and problem, bit-identical trace). The
// guarantee holds only as long as NLopt runs go through NloptSolver; other code that calls NLopt's optimizer
// concurrently from another thread could draw from the same generator. The mutex is recursive: a problem
// whose evaluation itself runs an NloptSolver (nested, on the same thread) does not deadlock, but reseeds the
// shared generator.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "qtune/opt/solver.h"

namespace qtune::solvers {

enum class NloptAlgorithm {
  // global
  kCrs2,
  kIsres,
  kEsch,
  kDirectL,
  kMlsl,
  // derivative-free local
  kBobyqa,
  kSbplx,
  kNelderMead,
  kCobyla,
  kPraxis,
};

struct NloptOptions {
  // Initial step of the local algorithms (and of MLSL's local searches) per component, as a fraction of the
  // box width, in (0, 0.5). 0.1: a tenth of the box.
  double initial_step_fraction = 0.1;
  // Local stopping tolerances (NLopt's xtol_rel, ftol_rel, ftol_abs, xtol_abs), each >= 0 and 0 = off.
  // xtol_rel = 1e-8: stop once a step changes every component by less than 1e-8 of its magnitude; a local
  // run otherwise ends at the budget. Not applied to the global algorithms.
  double xtol_rel = 1e-8;
  double ftol_rel = 0.0;
  double ftol_abs = 0.0;
  double xtol_abs = 0.0;  // one value for every component
  // MLSL's subsidiary local optimizer, kBobyqa or kSbplx, and the relative x tolerance of its local searches
  // (> 0: without it the first local search would use the whole budget).
  NloptAlgorithm mlsl_local = NloptAlgorithm::kBobyqa;
  double mlsl_local_xtol_rel = 1e-4;
  // Population of crs2 and isres, parents of esch (with 1.5 times as many offspring), MLSL's samples per
  // iteration. 0: SolveOptions::population for crs2, isres and esch (the population of every population-based
  // solver, 30 by default as for RCGA and PSO), NLopt's default for MLSL (4 samples per iteration). CRS2 needs
  // at least n + 1 (checked at Solve, naming the population).
  int population = 0;

  // Throws qtune::InvalidInput naming the offending field and value.
  void Validate() const;
};

class NloptSolver : public opt::Solver {
 public:
  // Throws qtune::InvalidInput for invalid options.
  explicit NloptSolver(NloptAlgorithm algorithm, NloptOptions options = {});
  // By qtune name (the table above); throws qtune::InvalidInput for an unknown name.
  explicit NloptSolver(std::string_view name, NloptOptions options = {});

  std::string Name() const override;  // the qtune name, e.g. "bobyqa"
  NloptAlgorithm algorithm() const { return algorithm_; }
  bool IsGlobal() const;
  // NLopt's identifier of the algorithm, e.g. "NLOPT_LN_BOBYQA".
  std::string NloptName() const;
  const NloptOptions& options() const { return options_; }

 private:
  void DoSolve(opt::Evaluator& evaluator, const opt::SolveOptions& options,
               opt::SolveResult* result) const override;

  NloptAlgorithm algorithm_;
  NloptOptions options_;
};

// The qtune name -> algorithm map; throws qtune::InvalidInput "unknown NLopt algorithm 'x' (expected crs2,
// isres, ...)".
NloptAlgorithm ParseNloptAlgorithm(std::string_view name);
std::string NloptAlgorithmName(NloptAlgorithm algorithm);  // the qtune name
// An NloptSolver with default options; throws qtune::InvalidInput for an unknown name.
std::unique_ptr<opt::Solver> MakeNloptSolver(std::string_view name);
// The qtune names, globals first: crs2, isres, esch, direct-l, mlsl, bobyqa, sbplx, neldermead, cobyla,
// praxis.
std::vector<std::string> NloptAlgorithmNames();
// The table above, for the optimizer registry: the qtune name, whether it is a local algorithm (a refiner in a
// pipeline), and a one-line description.
struct NloptAlgorithmInfo {
  std::string_view name;
  bool local = false;
  std::string_view description;
};
std::vector<NloptAlgorithmInfo> NloptAlgorithms();

}  // namespace qtune::solvers
