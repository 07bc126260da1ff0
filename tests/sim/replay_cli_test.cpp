// `ugv replay-controller` gives what the controller gives when called directly.

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "test_temp.h"
#include "ugv/control/controller.h"
#include "ugv/core/csv.h"

namespace ugv {
namespace {

TEST(ReplayControllerCli, MatchesDirectCallsForEveryController) {
  const std::string dir = ugv::test::TempDirOfThisProcess();
  const std::string in = dir + "/replay_in.csv";
  std::ofstream(in)
      << "x_m,y_m,psi_rad,v_m_s,omega_rad_s,vx_world_m_s,vy_world_m_s,v_ref_m_s,psi_ref_rad\n"
         "0,0,0,0,0,0,0,0.45,0\n"
         "0.01,0,0.01,0.1,0.05,0.1,0.001,0.45,0.02\n"
         "0.03,0.001,0.02,0.13,0.02,0.13,0.003,0.4,-0.3\n";
  const double rows[3][9] = {{0, 0, 0, 0, 0, 0, 0, 0.45, 0},
                             {0.01, 0, 0.01, 0.1, 0.05, 0.1, 0.001, 0.45, 0.02},
                             {0.03, 0.001, 0.02, 0.13, 0.02, 0.13, 0.003, 0.4, -0.3}};
  for (const std::string& name : ControllerNames()) {
    const std::string out = dir + "/replay_out_" + name + ".csv";
    const std::string cmd = std::string(UGV_BIN_DIR) + "/ugv replay-controller --controller " +
                            name + " --in " + in + " --out " + out + " > /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    const CsvTable t = CsvTable::Read(out);
    ASSERT_EQ(t.rows(), 3u);
    const auto left = t.Numbers("pwm_left_us"), right = t.Numbers("pwm_right_us"),
               w = t.Numbers("omega_cmd");
    auto c = MakeController(name);
    for (int k = 0; k < 3; ++k) {
      ControllerInput ci;
      ci.pose = {rows[k][0], rows[k][1], rows[k][2]};
      ci.v_m_s = rows[k][3];
      ci.omega_rad_s = rows[k][4];
      ci.velocity_world_m_s = {rows[k][5], rows[k][6]};
      ci.v_ref_m_s = rows[k][7];
      ci.psi_ref_rad = rows[k][8];
      const ControllerOutput o = c->Compute(ci);
      EXPECT_EQ(left[k], o.pwm.left_us) << name << " row " << k;  // round-trip CSV: exact
      EXPECT_EQ(right[k], o.pwm.right_us) << name << " row " << k;
      EXPECT_EQ(w[k], o.omega_cmd) << name << " row " << k;
    }
  }
}

}  // namespace
}  // namespace ugv
