// A study's data for other tools (qtune study export).
//   csv: runs.csv, evaluations.csv (the tables, one row per run / evaluation), convergence.csv (per problem and
//        optimizer: the median, q1 and q3 over runs of the best-so-far cost on a grid of evaluation counts) and
//        ecdf.csv (per problem and optimizer: the fraction of (run, target) pairs reached within each evaluation
//        count of a log grid; targets: the spec's, else the default 51 of DefaultTargets). Columns: docs/studies.md.
//   iohprofiler: the file layout IOHexperimenter's analyzer logger writes and IOHanalyzer loads: one folder per
//        optimizer (IOHanalyzer's "algorithm"), in it per problem (function id = its position in the
//        specification, from 1) a meta file IOHprofiler_f{id}_{name}.json and data_f{id}_{name}/
//        IOHprofiler_f{id}_DIM{d}.dat with an "evaluations raw_y" header before each run and a row at each
//        improvement (and at the last evaluation).
// Both create `out` (which must not hold a file of the same name that is not a regular file) and return the
// files written. Only finished runs are exported.
// (runs.csv is the exception: it has a row for every stored run, failed ones included, as the runs table.)
//
// Files are overwritten, not merged; directories are created as needed. A grid of a (problem, optimizer) ends at
// its longest run's evaluation count, not at the budget. Doubles are written in their shortest round-trip form
// (an empty CSV field or "null" where not finite); text fields are quoted per RFC 4180 where needed.
// Errors: qtune::InvalidInput "<path>: exists and is not a directory", "<path>: cannot create the directory
// (...)", "<file>: exists and is not a file", "<file>: cannot write the file", "<file>: write failed", and the
// store's and the specification's (ExportCsv re-reads it for its targets). Files written before an error stay.
// Both load every stored run with its trace into memory, and read the store under its thread rule (store.h):
// a store opened for reading works, also while the study runs (what is committed is exported).
// These formats are qtune's additions for plots and IOHanalyzer; nothing here is from the paper.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "qtune/study/store.h"

namespace qtune::study {

// Writes out/runs.csv, evaluations.csv, convergence.csv and ecdf.csv; returns their paths in that order.
// convergence.csv: at each count n of ConvergenceGrid, the quartiles over runs of the best-so-far cost after n
// evaluations (a run that stopped earlier keeps its final best). ecdf.csv: at each count of LogGrid, the fraction
// of (run, target) pairs with best-so-far <= target; a problem with no target is left out.
std::vector<std::string> ExportCsv(const StudyStore& store, const std::filesystem::path& out);
// Writes one folder per optimizer (its label made file-name safe: characters other than letters, digits, '-'
// and '.' become '_', with '_' appended until folders are distinct), even for an optimizer without finished
// runs; returns the files written, each .dat before its meta file.
std::vector<std::string> ExportIohProfiler(const StudyStore& store, const std::filesystem::path& out);

// Evaluation counts of the convergence grid: every count up to 100, then 20 per decade and at most 200 linearly
// spaced, up to `budget` (included).
// Precisely the union of 1..min(budget, 100), LogGrid(budget) and round(budget i / 200) for i = 1..200 (at least
// 1), ascending and distinct. budget >= 1.
std::vector<long> ConvergenceGrid(long budget);
// Evaluation counts of the ECDF grid: 20 per decade from 1 to `budget` (included).
// round(10^(k/20)) for k = 0, 1, ... while 10^(k/20) <= budget, and budget itself; ascending and distinct.
// budget >= 1 (0 gives {0}).
std::vector<long> LogGrid(long budget);

}  // namespace qtune::study
