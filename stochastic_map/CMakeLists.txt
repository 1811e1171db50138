# stochastic_map/: the paper's incremental EKF (§2-§5). Filled by its own change.
