#pragma once

// Which sparse Cholesky a CeresBackend solve factorises with. Internal to src/backend.

#include <ceres/ceres.h>

namespace maskslam::detail {

/// Sets options.sparse_linear_algebra_library_type for a solve on `threads` threads. Returns false when
/// this Ceres has no sparse Cholesky for it; the caller then takes a dense solver.
///
/// One thread takes Eigen's sparse Cholesky. SuiteSparse's CHOLMOD (5.12, as Debian bookworm ships it) opens
/// an OpenMP team of four threads inside every supernodal factorisation of more than 128 columns, whatever
/// num_threads says, so with it a one-thread backend, and a deterministic System with it, would not stay on
/// its caller's thread. Those threads clear and fill workspace, while the arithmetic is the BLAS's, so they
/// gain CHOLMOD little: on the 3,000-frame endoscope map's final global BA (622 poses, 239,457 residuals)
/// Eigen's took 5.73 s, CHOLMOD's 5.32 s. More threads keep CHOLMOD, Ceres' default.
inline bool choose_sparse_cholesky(ceres::Solver::Options& options, int threads) {
  if (threads > 1 && ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
    options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    return true;
  }
  if (!ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) return false;
  options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  return true;
}

}  // namespace maskslam::detail
