// ugv replay-controller: run a controller step by step on recorded inputs
// (one row per Ts = 0.1 s), as the companion process or a ROS node would call it.

#include <fmt/format.h>

#include <filesystem>
#include <memory>

#include "command.h"
#include "output_paths.h"
#include "sim_options.h"
#include "ugv/control/controller.h"
#include "ugv/core/csv.h"
#include "ugv/core/error.h"

namespace ugv::cli {
namespace {

struct Options {
  std::string controller;
  std::string in;
  std::string out;
};

const bool kRegistered = RegisterCommand({
    "replay-controller",
    "Run a controller on recorded inputs (pose, speeds, APF references), one row per Ts = 0.1 s",
    43,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      app.add_option("--controller", o->controller, ControllerHelp())->required();
      app.add_option("--in", o->in,
                     "CSV with columns "
                     "x_m,y_m,psi_rad,v_m_s,omega_rad_s,vx_world_m_s,vy_world_m_s,v_ref_m_s,"
                     "psi_ref_rad")
          ->required();
      app.add_option("--out", o->out, "CSV with columns v_cmd,omega_cmd,pwm_left_us,pwm_right_us")
          ->required();
      return [o]() {
        constexpr double kTs = 0.1;
        CommandPaths().Input("--in", o->in).Output("--out", o->out).Check();
        auto controller = MakeController(o->controller, {}, kTs);
        const CsvTable table = CsvTable::Read(o->in);
        const auto x = table.Numbers("x_m"), y = table.Numbers("y_m"),
                   psi = table.Numbers("psi_rad");
        const auto v = table.Numbers("v_m_s"), w = table.Numbers("omega_rad_s");
        const auto vx = table.Numbers("vx_world_m_s"), vy = table.Numbers("vy_world_m_s");
        const auto vref = table.Numbers("v_ref_m_s"), psiref = table.Numbers("psi_ref_rad");
        if (table.rows() == 0) throw InputError(fmt::format("{}: no data rows", o->in));
        std::vector<std::vector<double>> cols(4);
        for (std::size_t k = 0; k < table.rows(); ++k) {
          ControllerInput in;
          in.pose = {x[k], y[k], psi[k]};
          in.v_m_s = v[k];
          in.omega_rad_s = w[k];
          in.velocity_world_m_s = {vx[k], vy[k]};
          in.v_ref_m_s = vref[k];
          in.psi_ref_rad = psiref[k];
          if (const auto bad = ImplausibleControllerInput(in))
            throw InputError(fmt::format("--in {} (line {}): {}", o->in, table.line(k), *bad));
          const ControllerOutput out = controller->Compute(in);
          cols[0].push_back(out.v_cmd);
          cols[1].push_back(out.omega_cmd);
          cols[2].push_back(out.pwm.left_us);
          cols[3].push_back(out.pwm.right_us);
        }
        if (const auto parent = std::filesystem::path(o->out).parent_path(); !parent.empty())
          EnsureOutputDirectory(parent.string(), "--out " + o->out + ": its directory");
        WriteCsv(o->out, {"v_cmd", "omega_cmd", "pwm_left_us", "pwm_right_us"}, cols);
        fmt::print("{}: {} rows through {} -> {}\n", o->in, table.rows(), controller->Name(),
                   o->out);
        return 0;
      };
    },
});

}  // namespace
}  // namespace ugv::cli
