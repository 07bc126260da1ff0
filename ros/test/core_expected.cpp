#include "core_expected.h"

#include "ugv/control/controller.h"
#include "ugv/guidance/apf.h"
#include "ugv/sim/mission.h"

namespace ugv_ros::test {

std::vector<Pwm> CoreControllerPwm(const std::string& name, const std::vector<InputSet>& sets) {
  auto c = ugv::MakeController(name, {}, 0.1);
  std::vector<Pwm> out;
  for (const InputSet& s : sets) {
    ugv::ControllerInput in;
    in.pose = {s.pose.x_m, s.pose.y_m, s.pose.psi_rad};
    in.v_m_s = s.v_m_s;
    in.omega_rad_s = s.omega_rad_s;
    in.velocity_world_m_s = in.pose.BodyToWorld({s.v_m_s, 0.0});
    in.v_ref_m_s = s.v_ref_m_s;
    in.psi_ref_rad = s.psi_ref_rad;
    const ugv::ControllerOutput o = c->Compute(in);
    out.push_back({o.pwm.left_us, o.pwm.right_us});
  }
  return out;
}

Reference CoreApf(const std::string& mission, const ugv_bridge::Pose& pose) {
  const ugv::Mission m = ugv::ResolveMission(mission);
  const ugv::ApfReference r =
      ugv::ComputeApf(m.apf, {pose.x_m, pose.y_m, pose.psi_rad}, m.goal_m, m.obstacles);
  return {r.v_ref_m_s, r.psi_ref_rad};
}

}  // namespace ugv_ros::test
