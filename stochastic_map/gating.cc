#include "stochastic_map/gating.h"

#include <boost/math/distributions/chi_squared.hpp>
#include <stdexcept>
#include <string>

namespace smap::stochastic_map {

double chi_square_quantile(double probability, int dof) {
  if (!(probability > 0.0 && probability < 1.0)) {
    throw std::invalid_argument("chi_square_quantile: probability must be in (0, 1), is " +
                                std::to_string(probability));
  }
  if (dof < 1) throw std::invalid_argument("chi_square_quantile: dof must be at least 1");
  const boost::math::chi_squared dist(dof);
  return boost::math::quantile(dist, probability);
}

Gate gate(const StochasticMap& map, const Constraint& constraint, double probability,
          Linearization linearization) {
  Gate g;
  g.dof = constraint.rows;
  g.threshold = chi_square_quantile(probability, g.dof);
  g.nis = map.innovation(constraint, linearization).nis;
  g.passed = g.nis <= g.threshold;
  return g;
}

Association nearest_neighbour(const StochasticMap& map, const std::vector<EntryId>& candidates,
                              const std::function<Constraint(EntryId)>& hypothesis,
                              double probability) {
  Association a;
  a.gates.reserve(candidates.size());
  double best = 0.0;
  for (const EntryId j : candidates) {
    const Gate g = gate(map, hypothesis(j), probability);
    a.gates.push_back(g);
    if (!g.passed) continue;
    ++a.passed;
    if (!a.entry || g.nis < best) {
      a.entry = j;
      best = g.nis;
    }
  }
  return a;
}

}  // namespace smap::stochastic_map
