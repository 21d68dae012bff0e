#pragma once

// Gaussian noise for test data that is made both with and without noise. std::normal_distribution requires a
// positive deviation, and the noise-free cases pass 0, so this scales a unit normal instead; libstdc++ draws
// z * stddev + mean, so for a positive deviation the values equal normal_distribution(0, sigma)'s.

#include <random>

namespace maskslam::test_support {

class GaussianNoise {
 public:
  explicit GaussianNoise(double sigma) : sigma_(sigma) {}

  template <class Engine>
  double operator()(Engine& engine) {
    return sigma_ * unit_(engine);
  }

 private:
  double sigma_;
  std::normal_distribution<double> unit_{0.0, 1.0};
};

}  // namespace maskslam::test_support
