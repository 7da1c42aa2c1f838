#include "pedestrian.h"

#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "geometry.h"
#include "world2d/world2d.h"

namespace world2d {

using namespace geom;

namespace {
void check(int flag, const char* what) {
  if (flag < 0) throw std::runtime_error(std::string("SUNDIALS ") + what + " failed with flag " + std::to_string(flag));
}
}  // namespace

PedestrianIntegrator::PedestrianIntegrator() {
  SUNContext ctx = nullptr;
  check(SUNContext_Create(nullptr, &ctx), "SUNContext_Create");
  ctx_ = ctx;
  N_Vector y = N_VNew_Serial(4, ctx);
  if (y == nullptr) throw std::runtime_error("SUNDIALS N_VNew_Serial failed");
  N_VConst(0.0, y);
  y_ = y;
  auto f = [](realtype t, N_Vector yv, N_Vector ydot, void* user) -> int {
    return rhs(t, yv, ydot, user);
  };
  void* mem = ERKStepCreate(f, 0.0, y, ctx);
  if (mem == nullptr) throw std::runtime_error("SUNDIALS ERKStepCreate failed");
  mem_ = mem;
  check(ERKStepSetUserData(mem, this), "ERKStepSetUserData");
  // The default 4th-order table (Zonneveld 5-3-4); fixed steps, no adaptivity.
  check(ERKStepSetOrder(mem, 4), "ERKStepSetOrder");
  check(ERKStepSetFixedStep(mem, 0.025), "ERKStepSetFixedStep");
  h_s_ = 0.025;
}

PedestrianIntegrator::~PedestrianIntegrator() {
  if (mem_ != nullptr) ERKStepFree(&mem_);
  if (y_ != nullptr) N_VDestroy(static_cast<N_Vector>(y_));
  if (ctx_ != nullptr) {
    SUNContext ctx = static_cast<SUNContext>(ctx_);
    SUNContext_Free(&ctx);
  }
}

int PedestrianIntegrator::rhs(double /*t*/, void* yv, void* ydotv, void* user) {
  auto* self = static_cast<PedestrianIntegrator*>(user);
  const Inputs& in = *self->inputs_;
  const PedestrianParams& p = self->params_;
  const double* y = N_VGetArrayPointer(static_cast<N_Vector>(yv));
  double* dy = N_VGetArrayPointer(static_cast<N_Vector>(ydotv));
  const Vec2 pos{y[0], y[1]}, vel{y[2], y[3]};
  const Vec2 to = in.target - pos;
  const double dist = norm(to);
  const Vec2 e = dist > 1e-9 ? (1.0 / dist) * to : Vec2{0.0, 0.0};
  // The robot: n points from it to the walker, cos_phi > 0 when it is ahead.
  const Vec2 d_robot = pos - in.robot;
  const double r_robot = norm(d_robot);
  const double gap_robot = r_robot - kHumanRadius_m - kRobotRadius_m;
  const Vec2 n = r_robot > 1e-9 ? (1.0 / r_robot) * d_robot : Vec2{0.0, 0.0};
  const double cos_phi = -dot(e, n);
  double speed = in.desired_speed_mps;
  if (in.final_target) speed *= std::min(1.0, dist / p.arrive_distance_m);
  // Yielding: a robot close ahead slows the walker down.
  const double near = std::clamp((gap_robot - p.yield_gap_m) / p.yield_range_m, 0.0, 1.0);
  speed *= 1.0 - std::max(0.0, cos_phi) * (1.0 - near);
  const Vec2 desired = speed * e;
  Vec2 acc = (1.0 / p.relaxation_s) * (desired - vel);
  if (in.edges != nullptr) {
    for (const Segment& s : *in.edges) {
      const Vec2 d = pos - closest_on_segment(pos, s.a, s.b);
      const double r = norm(d);
      const double gap = r - kHumanRadius_m;
      if (r < 1e-9 || gap > p.interaction_cutoff_m) continue;
      acc = acc + (p.wall_strength_mps2 * std::exp(-gap / p.wall_range_m) / r) * d;
    }
  }
  if (r_robot > 1e-9 && gap_robot < p.interaction_cutoff_m) {
    // Anisotropic: a robot ahead matters more than one behind. The push has a
    // sideways part to the walker's right, so a human meeting the robot steps
    // aside and walks on instead of stopping in front of it.
    const double weight = p.robot_anisotropy + (1.0 - p.robot_anisotropy) * 0.5 * (1.0 + cos_phi);
    const Vec2 right{e.y, -e.x};
    const double f = p.robot_strength_mps2 * weight * std::exp(-gap_robot / p.robot_range_m);
    acc = acc + f * (n + (p.robot_sidestep * std::max(0.0, cos_phi)) * right);
  }
  dy[0] = vel.x;
  dy[1] = vel.y;
  dy[2] = acc.x;
  dy[3] = acc.y;
  return 0;
}

void PedestrianIntegrator::advance(Vec2& position, Vec2& velocity, double h_s, const Inputs& in) {
  N_Vector y = static_cast<N_Vector>(y_);
  double* v = N_VGetArrayPointer(y);
  v[0] = position.x;
  v[1] = position.y;
  v[2] = velocity.x;
  v[3] = velocity.y;
  inputs_ = &in;
  if (h_s != h_s_) {
    check(ERKStepSetFixedStep(mem_, h_s), "ERKStepSetFixedStep");
    h_s_ = h_s;
  }
  // The inputs change between steps, so the stepper restarts each time; the
  // model is autonomous, so restarting at t = 0 keeps steps history-free.
  check(ERKStepReset(mem_, 0.0, y), "ERKStepReset");
  double t = 0.0;
  check(ERKStepEvolve(mem_, h_s, y, &t, ARK_ONE_STEP), "ERKStepEvolve");
  inputs_ = nullptr;
  position = {v[0], v[1]};
  velocity = {v[2], v[3]};
  const double cap = params_.max_speed_factor * in.desired_speed_mps;
  const double sp = norm(velocity);
  if (sp > cap) velocity = (cap / sp) * velocity;
}

}  // namespace world2d
