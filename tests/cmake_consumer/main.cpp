#include <iostream>
#include <maskslam/maskslam.hpp>

int main() {
  const maskslam::SE3d a = maskslam::SE3d::exp((maskslam::SE3d::Tangent() << 1, 2, 3, 0.1, 0.2, 0.3).finished());
  const double error = (a * a.inverse()).log().norm();
  try {
    throw maskslam::InputError("probe", "settings.yaml", 3);
  } catch (const maskslam::InputError& e) {
    std::cout << "consumer: " << e.what() << ", identity error " << error << "\n";
  }
  return error < 1e-12 ? 0 : 1;
}
