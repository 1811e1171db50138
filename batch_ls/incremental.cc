#include "smap/batch_ls/incremental.h"

#include <ceres/iteration_callback.h>
#include <ceres/loss_function.h>
#include <ceres/solver.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

#include "smap/batch_ls/cost_functions.h"
#include "smap/batch_ls/initialization.h"
#include "smap/batch_ls/manifolds.h"
#include "smap/batch_ls/solver_options.h"
#include "smap/datasets/describe.h"
#include "smap/geometry/angle.h"

namespace smap::batch_ls {

namespace {

using datasets::ArrivalStepKind;
using datasets::EdgeKind;
using datasets::NodeKind;

constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

// Polls BatchOptions::cancel after every iteration.
class CancelCallback final : public ceres::IterationCallback {
 public:
  explicit CancelCallback(const std::function<bool()>& cancel) : cancel_(cancel) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    if (cancel_ && cancel_()) {
      cancelled_ = true;
      return ceres::SOLVER_ABORT;
    }
    return ceres::SOLVER_CONTINUE;
  }
  bool cancelled() const { return cancelled_; }

 private:
  const std::function<bool()>& cancel_;
  bool cancelled_ = false;
};

}  // namespace

const char* to_string(ResolveSchedule schedule) {
  switch (schedule) {
    case ResolveSchedule::kEvery:
      return "every";
    case ResolveSchedule::kLoopClosures:
      return "loop-closures";
    case ResolveSchedule::kNever:
      return "never";
  }
  return "?";
}

IncrementalSolver::IncrementalSolver(const datasets::Graph& graph,
                                     const IncrementalOptions& options)
    : graph_(&graph), options_(options) {
  if (options.schedule == ResolveSchedule::kEvery && options.every == 0) {
    throw std::invalid_argument("incremental solver: re-solve every K steps needs K >= 1");
  }
  check_finite(graph);
  steps_ = datasets::arrival_steps(graph);
  const std::size_t n = graph.num_nodes();
  offset_.resize(n);
  std::size_t total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    offset_[i] = total;
    total += static_cast<std::size_t>(datasets::parameter_size(graph.nodes()[i].kind));
  }
  // Sized once: the parameter blocks Ceres holds pointers to never move.
  values_.resize(total);
  for (std::size_t i = 0; i < n; ++i) {
    const datasets::NodeValue& v = graph.nodes()[i].value;
    std::copy(v.data(), v.data() + v.size(), block(i));
  }
  arrived_.assign(n, false);
  in_problem_.assign(n, false);
  held_.assign(n, false);
  definite_prior_.assign(n, false);
  components_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    components_[i].parent = i;
    components_[i].first_pose = datasets::is_pose(graph.nodes()[i].kind) ? i : kNone;
    components_[i].pinned = graph.nodes()[i].fixed;
  }
  if (options.batch.problem.pose2_manifold) pose2_manifold_ = std::make_unique<Pose2Manifold>();
  pose3_manifold_ = std::make_unique<Pose3Manifold>();
  for (const auto& [kind, loss] : options.batch.problem.robust_loss)
    losses_[kind] = make_loss(loss);
  ceres::Problem::Options problem;
  // The manifolds and losses are shared by many blocks and owned here; the cost
  // functions are owned by the problem.
  problem.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_ = std::make_unique<ceres::Problem>(problem);
}

IncrementalSolver::~IncrementalSolver() = default;

std::size_t IncrementalSolver::find(std::size_t i) {
  while (components_[i].parent != i) {
    components_[i].parent = components_[components_[i].parent].parent;
    i = components_[i].parent;
  }
  return i;
}

void IncrementalSolver::unite(std::size_t a, std::size_t b) {
  a = find(a);
  b = find(b);
  if (a == b) return;
  if (b < a) std::swap(a, b);
  Component& into = components_[a];
  const Component& from = components_[b];
  into.first_pose = std::min(into.first_pose, from.first_pose);
  into.pinned = into.pinned || from.pinned;
  into.pinned_points += from.pinned_points;
  components_[b].parent = a;
}

void IncrementalSolver::add_block(std::size_t node) {
  if (in_problem_[node]) return;
  const NodeKind kind = graph_->nodes()[node].kind;
  ceres::Manifold* manifold = nullptr;
  if (kind == NodeKind::kPose2) manifold = pose2_manifold_.get();
  if (kind == NodeKind::kPose3) manifold = pose3_manifold_.get();
  problem_->AddParameterBlock(block(node), datasets::parameter_size(kind), manifold);
  in_problem_[node] = true;
  if (graph_->nodes()[node].fixed) {
    problem_->SetParameterBlockConstant(block(node));
    held_[node] = true;
  }
}

void IncrementalSolver::add_edge(std::size_t e) {
  const datasets::Edge& edge = graph_->edges()[e];
  // A bad edge throws here, before anything is handed to Ceres.
  std::unique_ptr<ceres::CostFunction> cost =
      create_cost_function(*graph_, e, options_.batch.problem.cost);
  std::vector<double*> blocks;
  blocks.reserve(edge.nodes.size());
  for (const datasets::NodeId id : edge.nodes) {
    const std::size_t i = graph_->index_of(id);
    add_block(i);
    blocks.push_back(block(i));
  }
  for (std::size_t k = 1; k < edge.nodes.size(); ++k) {
    unite(graph_->index_of(edge.nodes[0]), graph_->index_of(edge.nodes[k]));
  }
  if (edge.kind == EdgeKind::kPrior && pins_its_node(edge)) {
    const std::size_t i = graph_->index_of(edge.nodes[0]);
    if (datasets::is_pose(graph_->nodes()[i].kind)) {
      components_[find(i)].pinned = true;
    } else if (!definite_prior_[i]) {
      definite_prior_[i] = true;
      ++components_[find(i)].pinned_points;
    }
  }
  const auto loss = losses_.find(edge.kind);
  ceres::LossFunction* rho = loss == losses_.end() ? nullptr : loss->second.get();
  problem_->AddResidualBlock(cost.release(), rho, blocks);  // the problem owns the cost
}

void IncrementalSolver::update_gauge() {
  // choose_gauge() of G_t: a component is pinned by a fixed node, a definite pose prior or
  // enough points with definite priors (2 in 2-D, 3 in 3-D); otherwise its first pose in
  // node order is held — the filter's world frame. Components merge as loops close, so
  // an anchor may have to be released.
  const std::size_t points_to_pin = graph_->dimension() == 3 ? 3 : 2;
  std::vector<bool> anchor(graph_->num_nodes(), false);
  for (std::size_t i = 0; i < graph_->num_nodes(); ++i) {
    if (!in_problem_[i] || find(i) != i) continue;
    const Component& c = components_[i];
    if (c.pinned || c.pinned_points >= points_to_pin) continue;
    if (c.first_pose == kNone) {
      throw std::invalid_argument(datasets::with_source(
          *graph_, "incremental solver, step " + std::to_string(done_) +
                       ": the connected component of " + datasets::describe_node(*graph_, i) +
                       " has no pose to hold constant and no prior that pins it"));
    }
    anchor[c.first_pose] = true;
  }
  for (std::size_t i = 0; i < graph_->num_nodes(); ++i) {
    if (!in_problem_[i]) continue;
    const bool hold = anchor[i] || graph_->nodes()[i].fixed;
    if (hold == held_[i]) continue;
    if (hold) {
      problem_->SetParameterBlockConstant(block(i));
    } else {
      problem_->SetParameterBlockVariable(block(i));
    }
    held_[i] = hold;
  }
}

bool IncrementalSolver::scheduled() const {
  if (options_.resolve_at_end && done_ == steps_.size()) return true;
  switch (options_.schedule) {
    case ResolveSchedule::kEvery:
      return done_ % options_.every == 0;
    case ResolveSchedule::kLoopClosures:
      return datasets::is_loop_closure(steps_[done_ - 1]);
    case ResolveSchedule::kNever:
      return false;
  }
  return false;
}

bool IncrementalSolver::step() {
  if (done_ == steps_.size()) return false;
  const datasets::ArrivalStep& s = steps_[done_];
  const auto where = [&] {
    return "incremental solver, step " + std::to_string(done_ + 1) + " of " +
           std::to_string(steps_.size()) + ", ";
  };
  try {
    switch (s.kind) {
      case ArrivalStepKind::kRoot:
        if (s.prior) {
          // Case I-a, as the filter: the prior's mean is the root's value.
          const datasets::Edge& prior = graph_->edges()[s.edge];
          std::copy(prior.z.data(), prior.z.data() + prior.z.size(), block(s.node));
          add_edge(s.edge);
        }
        break;
      case ArrivalStepKind::kCreate:
        if (!graph_->nodes()[s.node].fixed) {
          const datasets::Edge& creator = graph_->edges()[s.edge];
          const std::size_t a = graph_->index_of(creator.nodes[0]);
          const std::size_t b = graph_->index_of(creator.nodes[1]);
          const std::size_t other = a == s.node ? b : a;
          const int size = datasets::parameter_size(graph_->nodes()[other].kind);
          const datasets::NodeValue v = compose_from_creator(
              *graph_, s.edge, s.node, Eigen::Map<const Eigen::VectorXd>(block(other), size));
          std::copy(v.data(), v.data() + v.size(), block(s.node));
        }
        add_edge(s.edge);
        break;
      case ArrivalStepKind::kConstraint:
        add_edge(s.edge);
        at_optimum_ = false;
        break;
    }
  } catch (const std::invalid_argument& error) {
    throw std::invalid_argument(datasets::with_source(
        *graph_, where() + datasets::describe_edge(*graph_, s.edge) + ": " + error.what()));
  }
  arrived_[s.node] = true;
  ++done_;
  if (scheduled()) resolve();
  return true;
}

void IncrementalSolver::resolve() {
  update_gauge();
  ResolveRecord record;
  record.step = done_;
  if (problem_->NumResidualBlocks() == 0) {
    at_optimum_ = true;
    record.converged = true;
    record.termination = "CONVERGENCE";
    resolves_.push_back(record);
    return;
  }
  ceres::Solver::Options solver = ceres_solver_options(options_.batch);
  CancelCallback cancel(options_.batch.cancel);
  TailConvergence tail(options_.batch.tail_tolerance);
  solver.callbacks.push_back(&cancel);  // not owned; outlive Solve
  solver.callbacks.push_back(&tail);
  std::string error;
  if (!solver.IsValid(&error)) throw std::invalid_argument("solver options: " + error);
  // Every re-solve: a block held constant by the gauge since the last one may carry the bound.
  if (options_.batch.line_search != LineSearch::kOff) enable_line_search(*problem_);
  ceres::Solver::Summary summary;
  ceres::Solve(solver, problem_.get(), &summary);
  record.iterations =
      summary.iterations.empty() ? 0 : static_cast<int>(summary.iterations.size()) - 1;
  if (cancel.cancelled()) {
    throw Cancelled(record.iterations,
                    datasets::with_source(*graph_, "incremental solve cancelled at step " +
                                                       std::to_string(done_) + " of " +
                                                       std::to_string(steps_.size())));
  }
  if (summary.termination_type == ceres::FAILURE ||
      summary.termination_type == ceres::USER_FAILURE) {
    throw std::domain_error(datasets::with_source(
        *graph_, "incremental solve failed at step " + std::to_string(done_) + " (" +
                     ceres::TerminationTypeToString(summary.termination_type) +
                     "): " + summary.message));
  }
  record.converged = tail.termination(summary) == ceres::CONVERGENCE;
  record.termination = ceres::TerminationTypeToString(tail.termination(summary));
  record.seconds = summary.total_time_in_seconds;
  resolves_.push_back(record);
  at_optimum_ = true;
}

datasets::Estimate IncrementalSolver::estimate() const {
  datasets::Estimate x;
  x.reserve(graph_->num_nodes());
  for (std::size_t i = 0; i < graph_->num_nodes(); ++i) {
    const NodeKind kind = graph_->nodes()[i].kind;
    const int size = datasets::parameter_size(kind);
    datasets::NodeValue v = Eigen::Map<const Eigen::VectorXd>(values_.data() + offset_[i], size);
    if (kind == NodeKind::kPose2) v(2) = geometry::wrap_angle(v(2));
    x.push_back(v);
  }
  return x;
}

std::vector<std::size_t> IncrementalSolver::held() const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < held_.size(); ++i) {
    if (held_[i]) out.push_back(i);
  }
  return out;
}

}  // namespace smap::batch_ls
