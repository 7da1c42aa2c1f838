// The walking human's smooth pedestrian model (a social-force model in the
// manner of Helbing & Molnar): relaxation towards the desired velocity plus
// exponential repulsion from obstacle edges and from the robot. SUNDIALS
// ARKODE ERKStep integrates it at a fixed step, one step per physics sub-step.
#pragma once

#include <vector>

#include "world2d/scene.h"

namespace world2d {

struct PedestrianParams {
  double relaxation_s = 0.5;     // time to reach the desired velocity
  double wall_strength_mps2 = 3.0;
  double wall_range_m = 0.12;    // decay length of the wall repulsion
  double robot_strength_mps2 = 3.0;  // the human yields a little
  double robot_range_m = 0.4;
  double robot_anisotropy = 0.35;  // weight of a robot behind the walker
  double robot_sidestep = 0.8;     // sideways share of the robot push (robot ahead)
  double yield_gap_m = 0.05;       // desired speed is 0 at this gap to a robot ahead
  double yield_range_m = 0.6;      // ...and full beyond yield_gap + yield_range
  double interaction_cutoff_m = 1.0;  // edges farther than this are ignored
  double arrive_distance_m = 0.6;     // slows down over the last stretch
  double max_speed_factor = 1.3;      // |v| <= factor * desired speed
};

struct Segment {
  Vec2 a, b;
};

class PedestrianIntegrator {
 public:
  PedestrianIntegrator();
  ~PedestrianIntegrator();
  PedestrianIntegrator(const PedestrianIntegrator&) = delete;
  PedestrianIntegrator& operator=(const PedestrianIntegrator&) = delete;

  struct Inputs {
    Vec2 target;          // current waypoint
    bool final_target = false;  // slow down and stop there
    double desired_speed_mps = 0.5;
    Vec2 robot;           // held fixed over the step
    const std::vector<Segment>* edges = nullptr;  // nearby obstacle edges
  };

  // Integrates [x, y, vx, vy] over one fixed step h_s.
  void advance(Vec2& position, Vec2& velocity, double h_s, const Inputs& in);
  const PedestrianParams& params() const { return params_; }

 private:
  static int rhs(double t, void* y, void* ydot, void* user);  // N_Vector erased
  PedestrianParams params_;
  const Inputs* inputs_ = nullptr;
  void* ctx_ = nullptr;  // SUNContext
  void* y_ = nullptr;    // N_Vector
  void* mem_ = nullptr;  // ERKStep memory
  double h_s_ = 0.0;
};

}  // namespace world2d
