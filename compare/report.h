// The comparison report: every run scored by the one objective, each filter measured
// against the batch optimum and every run against the truth (compare/metrics.h), written
// as JSON (schema in docs/REPORT.md), CSV series for the plots, and a terminal table.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "smap/compare/metrics.h"
#include "smap/compare/online_report.h"
#include "smap/datasets/graph.h"

namespace smap::compare {

/// Schema identifier written as the report's "schema" key.
inline constexpr const char* kReportSchema = "smap.compare/1";

struct DatasetInfo {
  std::string path;   ///< where the graph came from (Graph::source() unless given)
  int dimension = 0;  ///< 2 or 3 (−1 mixed, 0 empty), as Graph::dimension()
  std::size_t nodes = 0;
  std::size_t poses = 0;      ///< pose2/pose3 nodes
  std::size_t landmarks = 0;  ///< point2/point3 nodes
  std::size_t edges = 0;
};
DatasetInfo describe(const datasets::Graph& graph);

/// What the report says of one run on its own.
struct RunSummary {
  std::string solver;
  RunScore score;
  double time_s = kNotAvailable;      ///< wall time, seconds
  double cpu_time_s = kNotAvailable;  ///< seconds
  std::size_t peak_rss_bytes = 0;     ///< 0: not measured
  std::size_t steps = 0;
  nlohmann::ordered_json details;
};

/// A node as the CSV series name it.
struct NodeLabel {
  datasets::NodeId id = 0;
  datasets::NodeKind kind = datasets::NodeKind::kPose2;
};

struct ComparisonReport {
  DatasetInfo dataset;
  CompareOptions options;
  std::vector<RunSummary> runs;                    ///< in the order given
  std::vector<FilterVsOptimum> filter_vs_optimum;  ///< every run but the optimum; empty
                                                   ///< when no run has the optimum's name
  bool has_truth = false;
  std::vector<VsTruth> vs_truth;  ///< every run, when a truth was given
  // Kept for the CSV series and the plots:
  std::vector<NodeLabel> nodes;   ///< per graph node
  std::vector<SolverRun> inputs;  ///< the runs as given
  datasets::Estimate truth;       ///< empty without truth
  /// `smap compare --online`: the online comparison's rows (compare/online.h); written as
  /// the JSON key "online" and online.csv when not empty.
  std::vector<OnlineRow> online;
};

/// Scores every run with the shared objective, compares each run other than
/// options.optimum with the run of that name, and every run with `truth` when it is not
/// null. Throws std::invalid_argument when a run (or the truth) does not fit the graph or
/// two runs share a name.
ComparisonReport compare_runs(const datasets::Graph& graph, const std::vector<SolverRun>& runs,
                              const datasets::Estimate* truth, const CompareOptions& options = {});

/// The report as JSON (docs/REPORT.md); non-finite numbers become null.
nlohmann::ordered_json to_json(const ComparisonReport& report);

/// Writes the JSON report to `path` (pretty-printed) through a temporary file beside it
/// and a rename, so that readers never see half a report. Throws std::runtime_error
/// naming the path when it cannot be written.
void write_json(const ComparisonReport& report, const std::string& path);

/// File names inside a report directory.
inline constexpr const char* kReportJson = "report.json";
inline constexpr const char* kNodesCsv = "nodes.csv";
inline constexpr const char* kStepsCsv = "steps.csv";

/// The per-node series: one row per kept node of every run, and rows of solver "truth".
std::string format_nodes_csv(const ComparisonReport& report);
/// The per-step series of the runs that have steps (header only when none has).
std::string format_steps_csv(const ComparisonReport& report);
/// Writes nodes.csv and steps.csv (and online.csv when there are online rows) into `dir`
/// (created if missing), each atomically.
void write_csv(const ComparisonReport& report, const std::string& dir);
/// report.json, nodes.csv and steps.csv in `dir`: what scripts/plot_report.py reads.
void write_report_dir(const ComparisonReport& report, const std::string& dir);

/// A fixed-width table, one row per solver: objective, ratio to the optimum, RMSEs, KL,
/// NEES, (ATE and NEES against the truth), time and memory. "-" marks a value not available.
std::string format_table(const ComparisonReport& report);

/// Writes `content` to `path` through a temporary file in the same directory and a rename
/// (datasets::write_text_file: termination signals blocked until the rename, so
/// neither a failure nor SIGINT/SIGTERM leaves a temporary file or half a report).
/// Throws std::runtime_error naming the path on failure.
void write_file_atomically(const std::string& path, const std::string& content);

}  // namespace smap::compare
