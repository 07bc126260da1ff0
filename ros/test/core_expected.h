#pragma once
// The core library's answers for the equivalence tests, computed in a C++20
// translation unit (core_expected.cpp) straight from ugv::MakeController and
// ugv::ComputeApf, independently of the nodes' code path.
#include <string>
#include <vector>

#include "core_bridge.h"

namespace ugv_ros::test {

struct InputSet {
  ugv_bridge::Pose pose;
  double v_m_s = 0.0, omega_rad_s = 0.0, v_ref_m_s = 0.0, psi_ref_rad = 0.0;
};
struct Pwm {
  double left_us = 0.0, right_us = 0.0;
};
/// A fresh controller `name` (Ts 0.1 s) fed `sets` in order.
std::vector<Pwm> CoreControllerPwm(const std::string& name, const std::vector<InputSet>& sets);

struct Reference {
  double v_ref_m_s = 0.0, psi_ref_rad = 0.0;
};
/// ugv::ComputeApf for the mission's APF parameters, goal and obstacles.
Reference CoreApf(const std::string& mission, const ugv_bridge::Pose& pose);

}  // namespace ugv_ros::test
