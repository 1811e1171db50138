#include "datasets/graph_builder.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>

#include "datasets/information.h"
#include "datasets/initial_guess.h"

namespace smap::datasets {

namespace {

// The value a node created from the edges holds until the spanning tree sets it.
NodeValue unset_value(NodeKind kind) {
  NodeValue v = NodeValue::Zero(parameter_size(kind));
  if (kind == NodeKind::kPose3) v(6) = 1.0;  // identity quaternion (x, y, z, w)
  return v;
}

std::string format_double(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", x);
  return buffer;
}

}  // namespace

GraphBuilder::GraphBuilder(LineScanner& scanner, const ReadOptions& options, ReadReport& report)
    : scanner_(scanner), options_(options), report_(report) {
  const auto [vertex_lines, other_lines] = scanner_.count_lines();
  vertices_.reserve(vertex_lines);
  vertex_index_.reserve(vertex_lines);
  edges_.reserve(other_lines);
  edge_tags_.reserve(other_lines);
  edge_kinds_.reserve(other_lines);
}

void GraphBuilder::fail_at(std::size_t line, const std::string& message) const {
  throw ParseError(scanner_.name(), line, message);
}

void GraphBuilder::add_vertex(NodeId id, NodeKind kind, NodeValue value) {
  const auto [it, inserted] = vertex_index_.emplace(id, vertices_.size());
  if (!inserted) {
    scanner_.fail("duplicate vertex id " + std::to_string(id) + " (first defined on line " +
                  std::to_string(vertices_[it->second].line) + ")");
  }
  Node node;
  node.id = id;
  node.kind = kind;
  node.value = std::move(value);
  node.line = scanner_.line();
  vertices_.push_back(std::move(node));
}

void GraphBuilder::add_edge(std::string_view tag, Edge&& edge, std::array<NodeKind, 2> kinds) {
  if (edge.nodes.size() == 2 && edge.nodes[0] == edge.nodes[1]) {
    scanner_.fail(std::string(tag) + " from node " + std::to_string(edge.nodes[0]) + " to itself");
  }
  edge.line = scanner_.line();
  edges_.push_back(std::move(edge));
  edge_tags_.push_back(tag);
  edge_kinds_.push_back(kinds);
}

void GraphBuilder::add_fixed(NodeId id) { fixed_.emplace_back(id, scanner_.line()); }

void GraphBuilder::check_information(Information& omega, int split) {
  if (!omega.allFinite()) {
    scanner_.fail("information matrix overflows: an entry is beyond the range of double");
  }
  if (is_positive_definite(omega)) return;
  if (options_.repair_information && split > 0) {
    Information repaired = block_diagonal(omega, split);
    if (is_positive_definite(repaired)) {
      omega = std::move(repaired);
      ++report_.repaired_information;
      return;
    }
    scanner_.fail("information matrix is not positive definite (smallest eigenvalue " +
                  format_double(smallest_eigenvalue(omega)) + "), nor is its block-diagonal part");
  }
  scanner_.fail("information matrix is not positive definite (smallest eigenvalue " +
                format_double(smallest_eigenvalue(omega)) + ")");
}

void GraphBuilder::check_converted_information(const Information& omega) const {
  if (!omega.allFinite()) {
    scanner_.fail(
        "information matrix overflows once converted to the measurement-frame error: an "
        "entry is beyond the range of double");
  }
  if (is_positive_definite(omega)) return;
  scanner_.fail(
      "information matrix is not positive definite once converted to the measurement-frame "
      "error (smallest eigenvalue " +
      format_double(smallest_eigenvalue(omega)) +
      "): the matrix as written is too ill-conditioned to convert");
}

void GraphBuilder::normalise_quaternion(double* q) const {
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (norm < 1e-6) scanner_.fail("zero quaternion");
  if (std::abs(norm - 1.0) > 1e-2) {
    scanner_.fail("quaternion is not of unit length (norm " + format_double(norm) + ")");
  }
  if (std::abs(norm - 1.0) <= 1e-12) return;
  for (int k = 0; k < 4; ++k) q[k] /= norm;
}

void GraphBuilder::create_nodes_from_edges(Graph& graph) const {
  // Kind and first line of every id, in order of first appearance.
  std::unordered_map<NodeId, std::size_t> seen;  // id → index into `order`
  std::vector<Node> order;
  seen.reserve(edges_.size() + 1);
  order.reserve(edges_.size() + 1);
  for (std::size_t e = 0; e < edges_.size(); ++e) {
    const Edge& edge = edges_[e];
    for (std::size_t k = 0; k < edge.nodes.size(); ++k) {
      const NodeId id = edge.nodes[k];
      const NodeKind kind = edge_kinds_[e][k];
      const auto [it, inserted] = seen.emplace(id, order.size());
      if (inserted) {
        Node node;
        node.id = id;
        node.kind = kind;
        node.value = unset_value(kind);
        node.line = edge.line;
        order.push_back(std::move(node));
      } else if (order[it->second].kind != kind) {
        fail_at(edge.line, std::string(edge_tags_[e]) + " uses node " + std::to_string(id) +
                               " as a " + to_string(kind) + ", but line " +
                               std::to_string(order[it->second].line) + " made it a " +
                               to_string(order[it->second].kind));
      }
    }
  }
  for (Node& node : order) graph.add_node(std::move(node));
}

Graph GraphBuilder::build() {
  if (vertices_.empty() && edges_.empty()) {
    throw ParseError(scanner_.name(), 0, "empty file: no vertex or edge lines");
  }
  Graph graph(scanner_.name());
  const bool has_vertices = !vertices_.empty();
  graph.reserve(has_vertices ? vertices_.size() : 2 * edges_.size(), edges_.size());
  if (has_vertices) {
    for (std::size_t e = 0; e < edges_.size(); ++e) {
      for (const NodeId id : edges_[e].nodes) {
        if (vertex_index_.count(id) == 0) {
          fail_at(edges_[e].line, std::string(edge_tags_[e]) + " refers to node " +
                                      std::to_string(id) + ", which has no vertex line");
        }
      }
    }
    for (Node& node : vertices_) graph.add_node(std::move(node));
  } else {
    create_nodes_from_edges(graph);
  }
  for (std::size_t e = 0; e < edges_.size(); ++e) {
    const std::size_t line = edges_[e].line;
    try {
      graph.add_edge(std::move(edges_[e]));
    } catch (const std::invalid_argument& error) {
      fail_at(line, std::string(edge_tags_[e]) + ": " + error.what());
    }
  }
  for (const auto& [id, line] : fixed_) {
    const std::optional<std::size_t> index = graph.find(id);
    if (!index) fail_at(line, "FIX of unknown node " + std::to_string(id));
    graph.mutable_node(*index).fixed = true;
  }
  if (!has_vertices) {
    // Composing finite measurements can still overflow (two steps of 1e308): a graph must
    // not hold a non-finite estimate, so such a file is bad input, named at the line that
    // brought the node in.
    const Estimate values = spanning_tree_estimate(graph);
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (values[i].allFinite()) continue;
      const Node& node = graph.nodes()[i];
      fail_at(node.line, "initial estimate of node " + std::to_string(node.id) +
                             ", composed along the edges, overflows: the measurements are "
                             "beyond the range of double");
    }
    graph.set_values(values);
    report_.initial_from_edges = true;
  }
  report_.comment_lines = scanner_.comment_lines();
  vertices_.clear();
  vertex_index_.clear();
  edges_.clear();
  edge_tags_.clear();
  edge_kinds_.clear();
  return graph;
}

}  // namespace smap::datasets
