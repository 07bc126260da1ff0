#include "ugv/sim/mission_navigator.h"

#include <cmath>

#include "ugv/core/angles.h"
#include "ugv/core/error.h"

namespace ugv {
namespace {

constexpr RecoveryKind kOrder[kRecoveryKinds] = {RecoveryKind::kReplan, RecoveryKind::kSpin,
                                                 RecoveryKind::kBackUp, RecoveryKind::kWait};
// A robot farther than this from its path gets a new one (not counted as a recovery).
constexpr double kOffPathReplanM = 1.0;

int Slot(RecoveryKind k) { return static_cast<int>(k) - 1; }

}  // namespace

void ProgressChecker::Reset(double t_s, Vec2 q) {
  base_ = q;
  base_t_s_ = t_s;
}

bool ProgressChecker::Stuck(const ProgressCheckerParams& p, double t_s, Vec2 q) {
  if ((q - base_).Norm() > p.required_movement_radius_m) {
    Reset(t_s, q);
    return false;
  }
  return t_s - base_t_s_ > p.movement_time_allowance_s;
}

Navigator::Navigator(const Mission& m)
    : world_(m.world),
      scanner_(m.scanner),
      params_(m.navigation),
      goal_(m.goal_m),
      collision_radius_m_(m.collision_radius_m),
      conic_distance_m_(m.apf.d_m) {
  UGV_DEMAND(world_ != nullptr);
  Reset();
}

void Navigator::Reset() {
  costmap_ = std::shared_ptr<const Costmap>(world_, &world_->costmap);
  layer_.reset();
  sensor_replans_ = 0;
  last_sensor_replan_s_ = -1e9;
  plan_ = world_->initial;
  plan_start_ = world_->start.Position();
  has_path_ = plan_.found();
  if (has_path_) path_ = MakePath(plan_.path);
  at_ = PathProjection{};
  projected_ = false;
  progress_.Reset(0.0, world_->start.Position());
  counts_ = {};
  started_ = 0;
  replans_ = 0;
  active_ = RecoveryKind::kNone;
}

void Navigator::Replan(Vec2 from) {
  plan_ = PlanOnGrid(*costmap_, from, goal_, params_.grid);
  plan_start_ = from;
  has_path_ = plan_.found();
  if (has_path_) path_ = MakePath(plan_.path);
  at_ = PathProjection{};
  projected_ = false;
  ++replans_;
}

void Navigator::ProjectOnPath(Vec2 q) {
  if (projected_ && q.x == projected_q_.x && q.y == projected_q_.y) return;
  at_ = Project(path_, q, at_);
  projected_ = true;
  projected_q_ = q;
}

double Navigator::ToGo(Vec2 q) {
  if (!has_path_) return (q - goal_).Norm();
  ProjectOnPath(q);
  return path_.length_m() - at_.arc_m + at_.lateral_m;
}

bool Navigator::ObserveScan(const LaserScan& scan, const Pose2& nav, double t_s) {
  if (layer_ == nullptr) layer_ = std::make_unique<ObstacleLayer>(world_->costmap.grid);
  const std::vector<GridIndex> fresh = layer_->Update(nav, scan, scanner_.layer);
  if (fresh.empty()) return false;
  // Blocked: a new cell within replan_clearance_m of the path ahead, at most once per
  // replan_period_s (as Nav2 replans at a rate), or at once within the collision radius.
  const bool due = t_s - last_sensor_replan_s_ >= scanner_.replan_period_s;
  bool blocked = !has_path_;
  for (std::size_t i = 0; !blocked && i < fresh.size(); ++i) {
    // News only when the costmap of the current path lacks it: a cell that a noisy return
    // cleared and marked again was planned around already.
    if (costmap_->grid.At(fresh[i]) == CellState::kOccupied) continue;
    const Vec2 q = costmap_->grid.CentreOf(fresh[i]);
    const double lateral = Project(path_, q, at_, path_.length_m()).lateral_m;
    blocked = lateral < collision_radius_m_ || (due && lateral < scanner_.replan_clearance_m);
  }
  if (!blocked) return false;
  costmap_ = std::make_shared<const Costmap>(Inflate(layer_->Overlay(), world_->costmap.params));
  Replan(nav.Position());
  ++sensor_replans_;
  last_sensor_replan_s_ = t_s;
  return true;
}

bool Navigator::NearestSensed(Vec2 q, double radius_m, Obstacle* out) const {
  if (layer_ == nullptr || layer_->marked() == 0) return false;
  const OccupancyGrid& g = costmap_->grid;
  const GridIndex c = g.CellOf(q);
  const int reach = static_cast<int>(std::ceil(radius_m / g.resolution_m));
  double best = radius_m * radius_m;
  bool found = false;
  for (int dy = -reach; dy <= reach; ++dy)
    for (int dx = -reach; dx <= reach; ++dx) {
      const GridIndex k{c.x + dx, c.y + dy};
      if (!g.Contains(k) || !layer_->Marked(k)) continue;
      // A mark beside a known obstacle is that obstacle seen from the estimated pose: the
      // APF repulses it already.
      if (world_->costmap.distance_m[g.Index(k)] <= 2.0 * g.resolution_m) continue;
      const Vec2 d = g.CentreOf(k) - q;
      const double d2 = d.x * d.x + d.y * d.y;
      if (d2 >= best) continue;
      best = d2;
      *out = {g.CentreOf(k), 0.5 * g.resolution_m};
      found = true;
    }
  return found;
}

StuckVerdict Navigator::CheckProgress(const StuckParams& params, StuckState& stuck, double t_s,
                                      const Pose2& nav, bool* restarted) {
  if (recovering()) return StuckVerdict::kProgressing;
  const int replans_before = replans();
  const double to_go = ToGo(nav.Position());
  if (replans() != replans_before) stuck = StuckState{};
  StuckState next;
  const StuckVerdict verdict = StuckStep(params, stuck, t_s, to_go, &next);
  if (restarted != nullptr)
    *restarted = !stuck.initialized || next.best_time_s != stuck.best_time_s;
  stuck = next;
  const bool still = progress_.Stuck(params_.progress, t_s, nav.Position());
  if (verdict != StuckVerdict::kStuck && !still) return verdict;
  if (!StartRecovery(t_s, nav)) return StuckVerdict::kStuck;
  return StuckVerdict::kProgressing;
}

bool Navigator::StartRecovery(double t_s, const Pose2& nav) {
  for (int tried = 0; tried < kRecoveryKinds; ++tried) {
    const RecoveryKind k = kOrder[(started_ + tried) % kRecoveryKinds];
    if (counts_[Slot(k)] >= params_.recovery.max_each) continue;
    ++counts_[Slot(k)];
    started_ += tried + 1;
    active_ = k;
    active_since_s_ = t_s;
    active_from_ = nav;
    turned_rad_ = 0.0;
    last_psi_ = nav.psi_rad;
    const Vec2 aim =
        has_path_
            ? CarrotFor(path_, nav.Position(), at_, params_.lookahead_m, conic_distance_m_).point
            : goal_;
    const Vec2 to = aim - nav.Position();
    spin_sign_ = AngleDiff(std::atan2(to.y, to.x), nav.psi_rad) < 0.0 ? -1.0 : 1.0;
    skip_ = k == RecoveryKind::kBackUp && !BackUpClear(nav);
    return true;
  }
  return false;
}

bool Navigator::BackUpClear(const Pose2& nav) const {
  const Vec2 back = nav.BodyToWorld({-1.0, 0.0});
  const double reach = params_.recovery.backup_distance_m;
  for (double s = 0.0; s <= reach + 1e-9; s += 0.5 * costmap_->grid.resolution_m)
    if (costmap_->DistanceAt(nav.Position() + s * back) < collision_radius_m_ + 0.02) return false;
  return true;
}

bool Navigator::RecoveryDone(double t_s, const Pose2& nav) const {
  const RecoveryParams& r = params_.recovery;
  const double elapsed = t_s - active_since_s_;
  switch (active_) {
    case RecoveryKind::kReplan:
      return true;
    case RecoveryKind::kSpin:
      return turned_rad_ >= r.spin_angle_rad || elapsed >= r.spin_timeout_s;
    case RecoveryKind::kBackUp:
      return skip_ || (nav.Position() - active_from_.Position()).Norm() >= r.backup_distance_m ||
             elapsed >= r.backup_timeout_s;
    case RecoveryKind::kWait:
      return elapsed >= r.wait_s;
    case RecoveryKind::kNone:
      break;
  }
  return true;
}

ControllerOutput Navigator::RecoveryOutput() const {
  ControllerOutput c;
  const RecoveryParams& r = params_.recovery;
  if (active_ == RecoveryKind::kSpin) {
    c.pwm = {-spin_sign_ * r.spin_pwm_us, spin_sign_ * r.spin_pwm_us};
    c.omega_cmd = spin_sign_ * r.spin_pwm_us / 20000.0;
    c.diag.mode = ControlMode::kTurnInPlace;
  } else if (active_ == RecoveryKind::kBackUp) {
    c.pwm = {-r.backup_pwm_us, -r.backup_pwm_us};
    c.v_cmd = -r.backup_pwm_us / 20000.0;
  }
  return c;
}

NavigatorCommand Navigator::Step(double t_s, const Pose2& nav) {
  NavigatorCommand cmd;
  if (active_ != RecoveryKind::kNone) {
    turned_rad_ += std::fabs(AngleDiff(nav.psi_rad, last_psi_));
    last_psi_ = nav.psi_rad;
    if (!RecoveryDone(t_s, nav)) {
      cmd.recovery = active_;
      cmd.direct = true;
      cmd.output = RecoveryOutput();
      cmd.carrot = nav.Position();
      return cmd;
    }
    active_ = RecoveryKind::kNone;
    Replan(nav.Position());
    progress_.Reset(t_s, nav.Position());
    cmd.resumed = true;
  }
  if (has_path_) {
    ProjectOnPath(nav.Position());
    if (at_.lateral_m > kOffPathReplanM) {
      Replan(nav.Position());
      if (has_path_) ProjectOnPath(nav.Position());
    }
  }
  if (!has_path_) {
    cmd.apf_goal = cmd.carrot = goal_;
    return cmd;
  }
  const Carrot c = CarrotFor(path_, nav.Position(), at_, params_.lookahead_m, conic_distance_m_);
  cmd.apf_goal = c.apf_goal;
  cmd.carrot = c.point;
  return cmd;
}

}  // namespace ugv
