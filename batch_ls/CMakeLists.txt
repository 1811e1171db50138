# batch_ls/: the Ceres batch least-squares solver. Filled by its own change.
