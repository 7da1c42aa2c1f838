// The Episode: Box2D world, robot, human, reward and termination.
#include <box2d/box2d.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "geometry.h"
#include "pedestrian.h"
#include "world2d/world2d.h"

namespace world2d {

using namespace geom;

// ---- Small free functions ------------------------------------------------------

Action clip_action(Action a) {
  const double v = std::isfinite(a.v_mps) ? a.v_mps : 0.0;
  const double w = std::isfinite(a.omega_rps) ? a.omega_rps : 0.0;
  return {std::clamp(v, 0.0, kMaxLinear_mps), std::clamp(w, -kMaxAngular_rps, kMaxAngular_rps)};
}

Action from_normalized(double a0, double a1) {
  a0 = std::isfinite(a0) ? std::clamp(a0, -1.0, 1.0) : -1.0;
  a1 = std::isfinite(a1) ? std::clamp(a1, -1.0, 1.0) : 0.0;
  return {0.5 * (a0 + 1.0) * kMaxLinear_mps, a1 * kMaxAngular_rps};
}

RewardParams RewardParams::training(double c) { return {-c / 2.0, c / 2.0, -c / 4.0, 0.0}; }
RewardParams RewardParams::demonstration(double c) { return {-c / 2.0, c, -c / 4.0, c / 100.0}; }

const char* to_string(Termination t) {
  switch (t) {
    case Termination::none: return "none";
    case Termination::collision: return "collision";
    case Termination::goal: return "goal";
    case Termination::timeout: return "timeout";
  }
  return "?";
}
const char* to_string(CollisionKind k) {
  switch (k) {
    case CollisionKind::none: return "none";
    case CollisionKind::wall: return "wall";
    case CollisionKind::furniture: return "furniture";
    case CollisionKind::human: return "human";
  }
  return "?";
}
const char* to_string(HumanMode m) {
  switch (m) {
    case HumanMode::towards_robot: return "towards_robot";
    case HumanMode::random_walk: return "random_walk";
    case HumanMode::static_human: return "static";
    case HumanMode::absent: return "absent";
    case HumanMode::replay: return "replay";
  }
  return "?";
}

double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);
  if (a <= -std::numbers::pi) a += 2.0 * std::numbers::pi;
  return a;
}

Polar relative_polar(const Pose2& robot, Vec2 target) {
  const double dx = target.x - robot.x, dy = target.y - robot.y;
  return {std::sqrt(dx * dx + dy * dy), wrap_angle(std::atan2(dy, dx) - robot.yaw)};
}

double sample_human_speed(common::Rng& rng) { return std::clamp(rng.normal(0.5, 0.3), 0.2, 1.2); }

Vec2 HumanTrajectory::position_at(double t_s) const {
  if (points.empty()) throw std::logic_error("HumanTrajectory: no points");
  if (t_s <= points.front().t_s) return {points.front().x, points.front().y};
  if (t_s >= points.back().t_s) return {points.back().x, points.back().y};
  const auto it = std::upper_bound(points.begin(), points.end(), t_s,
                                   [](double t, const TimedPoint& p) { return t < p.t_s; });
  const TimedPoint& b = *it;
  const TimedPoint& a = *(it - 1);
  const double u = (t_s - a.t_s) / (b.t_s - a.t_s);
  return {a.x + u * (b.x - a.x), a.y + u * (b.y - a.y)};
}

Vec2 HumanTrajectory::velocity_at(double t_s) const {
  if (points.size() < 2 || t_s < points.front().t_s || t_s >= points.back().t_s) return {0.0, 0.0};
  const auto it = std::upper_bound(points.begin(), points.end(), t_s,
                                   [](double t, const TimedPoint& p) { return t < p.t_s; });
  const TimedPoint& b = *it;
  const TimedPoint& a = *(it - 1);
  const double dt = b.t_s - a.t_s;
  return {(b.x - a.x) / dt, (b.y - a.y) / dt};
}

// ---- Episode ---------------------------------------------------------------------

namespace {

constexpr uintptr_t kTagWall = 1, kTagFurniture = 2, kTagHuman = 3, kTagRobot = 4;
uintptr_t tag(uintptr_t kind, size_t index) { return (kind << 32) | static_cast<uintptr_t>(index); }

constexpr double kSubstep_s = kControlDt_s / kPhysicsSubsteps;
constexpr int kVelocityIterations = 8;
constexpr int kPositionIterations = 3;
constexpr double kWaypointReached_m = 0.3;

}  // namespace

struct Episode::Impl {
  Scene scene;
  uint64_t hash = 0;
  bool have_scene = false;
  EpisodeSpec spec;
  OccupancyGrid robot_grid;
  OccupancyGrid human_grid;
  std::vector<Segment> edges;
  std::vector<Segment> near_edges;

  std::unique_ptr<b2World> world;
  b2Body* robot = nullptr;
  b2Body* human = nullptr;
  double v_mps = 0.0, omega_rps = 0.0;

  Pose2 start;
  Vec2 goal;
  HumanMode mode = HumanMode::absent;
  bool present = false;
  Vec2 hpos, hvel;
  double hyaw = 0.0;
  double hspeed = 0.0;
  std::vector<Vec2> hpath;
  size_t waypoint = 0;
  HumanTrajectory trajectory;
  PedestrianIntegrator pedestrian;

  int step = 0;
  Termination term = Termination::none;

  void set_scene(const Scene& s) {
    const uint64_t h = world2d::scene_hash(s);
    if (have_scene && h == hash) return;
    scene = s;
    hash = h;
    have_scene = true;
    robot_grid = OccupancyGrid::build(scene, kRobotRadius_m + kSampleMargin_m);
    human_grid = OccupancyGrid::build(scene, kHumanRadius_m + 0.05);
    edges.clear();
    for (const auto* list : {&scene.walls, &scene.furniture}) {
      for (const Block& b : *list) {
        for (size_t i = 0; i < b.footprint.size(); ++i) {
          edges.push_back({b.footprint[i], b.footprint[(i + 1) % b.footprint.size()]});
        }
      }
    }
  }

  const Room& pick_room(common::Rng& rng) const {
    if (!spec.room.empty()) {
      for (const Room& r : scene.rooms) {
        if (r.name == spec.room) return r;
      }
      throw std::runtime_error("Episode: scene '" + scene.name + "' has no room '" + spec.room + "'");
    }
    return scene.rooms[rng.below(scene.rooms.size())];
  }

  static std::optional<Vec2> sample_in(const Room& room, const OccupancyGrid& grid,
                                       common::Rng& rng, int attempts) {
    const Aabb b = bounds(room.area);
    for (int i = 0; i < attempts; ++i) {
      const Vec2 p{rng.uniform(b.lo.x, b.hi.x), rng.uniform(b.lo.y, b.hi.y)};
      if (point_in_polygon(room.area, p) && grid.is_free_at(p)) return p;
    }
    return std::nullopt;
  }

  bool connected(const OccupancyGrid& grid, Vec2 a, Vec2 b) const {
    return !astar(grid, grid.cell_of(a), grid.cell_of(b)).empty();
  }

  void place_robot_and_goal(common::Rng rng) {
    for (int attempt = 0; attempt < 60; ++attempt) {
      const Room* room = nullptr;
      if (spec.start) {
        start = *spec.start;
        room = spec.room.empty() ? room_containing(scene, {start.x, start.y}) : &pick_room(rng);
      } else {
        room = &pick_room(rng);
        const auto p = sample_in(*room, robot_grid, rng, 400);
        if (!p) continue;
        start = {p->x, p->y, rng.uniform(-std::numbers::pi, std::numbers::pi)};
      }
      const Vec2 s{start.x, start.y};
      if (spec.goal) {
        goal = *spec.goal;
        return;
      }
      if (room == nullptr) throw std::runtime_error("Episode: the given start lies in no room of '" + scene.name + "'");
      for (int g = 0; g < 300; ++g) {
        const auto q = sample_in(*room, robot_grid, rng, 50);
        if (!q) break;
        const double d = norm(*q - s);
        if (!(d > spec.min_goal_distance_m && d < spec.max_goal_distance_m)) continue;
        if (!connected(robot_grid, s, *q)) continue;
        if (spec.human_mode == HumanMode::towards_robot && plan_path(human_grid, *q, s).empty()) continue;
        goal = *q;
        return;
      }
      if (spec.start) break;  // a fixed start with no valid goal will not improve
    }
    throw std::runtime_error("Episode: no start/goal pair with " + std::to_string(spec.min_goal_distance_m) +
                             " m < d_G < " + std::to_string(spec.max_goal_distance_m) + " m found in '" +
                             scene.name + "'" + (spec.room.empty() ? "" : " room '" + spec.room + "'"));
  }

  void place_human(common::Rng rng) {
    mode = spec.human_mode;
    present = mode != HumanMode::absent;
    hpath.clear();
    waypoint = 0;
    hvel = {0.0, 0.0};
    hspeed = 0.0;
    const Vec2 s{start.x, start.y};
    const Room* room = room_containing(scene, s);
    switch (mode) {
      case HumanMode::absent:
        hpos = {0.0, 0.0};
        break;
      case HumanMode::towards_robot: {
        hspeed = spec.human_speed_mps ? *spec.human_speed_mps : sample_human_speed(rng);
        hpath = plan_path(human_grid, goal, s);
        if (hpath.empty()) throw std::runtime_error("Episode: no human path from the goal to the start in '" + scene.name + "'");
        hpos = hpath.front();
        waypoint = 1;
        break;
      }
      case HumanMode::random_walk: {
        hspeed = spec.human_speed_mps ? *spec.human_speed_mps : sample_human_speed(rng);
        if (room == nullptr) throw std::runtime_error("Episode: the start lies in no room");
        for (int i = 0; i < 400 && hpath.empty(); ++i) {
          const auto a = sample_in(*room, human_grid, rng, 50);
          const auto b = sample_in(*room, human_grid, rng, 50);
          if (!a || !b) continue;
          if (norm(*a - s) < 1.0 || norm(*b - goal) < 1.0 || norm(*b - *a) < 1.5) continue;
          hpath = plan_path(human_grid, *a, *b);
        }
        if (hpath.empty()) throw std::runtime_error("Episode: no random human walk found in '" + scene.name + "'");
        hpos = hpath.front();
        waypoint = 1;
        break;
      }
      case HumanMode::static_human: {
        if (spec.static_human) {
          hpos = *spec.static_human;
        } else {
          if (room == nullptr) throw std::runtime_error("Episode: the start lies in no room");
          bool found = false;
          for (int i = 0; i < 400 && !found; ++i) {
            const auto a = sample_in(*room, human_grid, rng, 50);
            if (a && norm(*a - s) >= 1.0 && norm(*a - goal) >= 0.8) {
              hpos = *a;
              found = true;
            }
          }
          if (!found) throw std::runtime_error("Episode: no spot for the static human in '" + scene.name + "'");
        }
        break;
      }
      case HumanMode::replay: {
        if (!spec.human_trajectory || spec.human_trajectory->points.empty()) {
          throw std::runtime_error("Episode: human mode 5 (replay) needs a human trajectory");
        }
        trajectory = *spec.human_trajectory;
        for (size_t i = 1; i < trajectory.points.size(); ++i) {
          if (!(trajectory.points[i].t_s > trajectory.points[i - 1].t_s)) {
            throw std::runtime_error("Episode: human trajectory times must increase (point " + std::to_string(i) + ")");
          }
        }
        hpos = trajectory.position_at(0.0);
        hvel = trajectory.velocity_at(0.0);
        break;
      }
    }
    if (present && norm(hpos - s) < kHumanRadius_m + kRobotRadius_m) {
      throw std::runtime_error("Episode: the human starts on top of the robot");
    }
  }

  void build_world() {
    world = std::make_unique<b2World>(b2Vec2(0.0f, 0.0f));
    b2BodyDef sd;
    b2Body* ground = world->CreateBody(&sd);
    auto add_blocks = [&](const std::vector<Block>& blocks, uintptr_t kind) {
      for (size_t i = 0; i < blocks.size(); ++i) {
        b2Vec2 v[b2_maxPolygonVertices];
        const Polygon& fp = blocks[i].footprint;
        for (size_t k = 0; k < fp.size(); ++k) v[k].Set(static_cast<float>(fp[k].x), static_cast<float>(fp[k].y));
        b2PolygonShape shape;
        shape.Set(v, static_cast<int32>(fp.size()));
        b2FixtureDef fd;
        fd.shape = &shape;
        fd.userData.pointer = tag(kind, i);
        ground->CreateFixture(&fd);
      }
    };
    add_blocks(scene.walls, kTagWall);
    add_blocks(scene.furniture, kTagFurniture);

    b2BodyDef rd;
    rd.type = b2_dynamicBody;
    rd.position.Set(static_cast<float>(start.x), static_cast<float>(start.y));
    rd.angle = static_cast<float>(start.yaw);
    rd.allowSleep = false;
    robot = world->CreateBody(&rd);
    b2CircleShape disc;
    disc.m_radius = static_cast<float>(kRobotRadius_m);
    b2FixtureDef fd;
    fd.shape = &disc;
    fd.density = 1.0f;
    fd.friction = 0.0f;
    fd.userData.pointer = tag(kTagRobot, 0);
    robot->CreateFixture(&fd);

    human = nullptr;
    if (present) {
      b2BodyDef hd;
      hd.type = b2_kinematicBody;
      hd.position.Set(static_cast<float>(hpos.x), static_cast<float>(hpos.y));
      hd.allowSleep = false;
      human = world->CreateBody(&hd);
      b2CircleShape hdisc;
      hdisc.m_radius = static_cast<float>(kHumanRadius_m);
      b2FixtureDef hf;
      hf.shape = &hdisc;
      hf.userData.pointer = tag(kTagHuman, 0);
      human->CreateFixture(&hf);
    }
  }

  void refresh_near_edges() {
    near_edges.clear();
    const double reach = pedestrian.params().interaction_cutoff_m + kHumanRadius_m + 0.2;
    for (const Segment& e : edges) {
      if (distance_to_segment(hpos, e.a, e.b) < reach) near_edges.push_back(e);
    }
  }

  // The human's position at the end of the coming sub-step.
  void advance_human(double t_end_s) {
    switch (mode) {
      case HumanMode::towards_robot:
      case HumanMode::random_walk: {
        while (waypoint + 1 < hpath.size() && norm(hpath[waypoint] - hpos) < kWaypointReached_m) ++waypoint;
        PedestrianIntegrator::Inputs in;
        in.target = hpath[std::min(waypoint, hpath.size() - 1)];
        in.final_target = waypoint + 1 >= hpath.size();
        in.desired_speed_mps = hspeed;
        const b2Vec2 rp = robot->GetPosition();
        in.robot = {rp.x, rp.y};
        in.edges = &near_edges;
        pedestrian.advance(hpos, hvel, kSubstep_s, in);
        break;
      }
      case HumanMode::replay:
        hpos = trajectory.position_at(t_end_s);
        hvel = trajectory.velocity_at(t_end_s);
        break;
      case HumanMode::static_human:
      case HumanMode::absent:
        break;
    }
    if (norm(hvel) > 0.05) hyaw = std::atan2(hvel.y, hvel.x);
  }

  Collision robot_contacts() const {
    Collision found;
    for (b2ContactEdge* ce = robot->GetContactList(); ce != nullptr; ce = ce->next) {
      b2Contact* c = ce->contact;
      b2Fixture* fa = c->GetFixtureA();
      b2Fixture* fb = c->GetFixtureB();
      if (!b2TestOverlap(fa->GetShape(), 0, fb->GetShape(), 0, fa->GetBody()->GetTransform(),
                         fb->GetBody()->GetTransform())) {
        continue;
      }
      b2Fixture* other = fa->GetBody() == robot ? fb : fa;
      const uintptr_t t = other->GetUserData().pointer;
      const uintptr_t kind = t >> 32;
      const size_t index = static_cast<size_t>(t & 0xffffffffu);
      // The human outranks furniture, furniture outranks walls.
      if (kind == kTagHuman) return {CollisionKind::human, {}};
      if (kind == kTagFurniture && found.kind != CollisionKind::furniture) {
        found = {CollisionKind::furniture, scene.furniture[index].name};
      } else if (kind == kTagWall && found.kind == CollisionKind::none) {
        found = {CollisionKind::wall, {}};
      }
    }
    return found;
  }

  Pose2 robot_pose() const {
    if (robot == nullptr) throw std::logic_error("Episode: no episode (reset not called or failed)");
    const b2Vec2 p = robot->GetPosition();
    return {p.x, p.y, wrap_angle(robot->GetAngle())};
  }
};

Episode::Episode() : impl_(std::make_unique<Impl>()) {}
Episode::~Episode() = default;
Episode::Episode(Episode&&) noexcept = default;
Episode& Episode::operator=(Episode&&) noexcept = default;

void Episode::reset(const Scene& scene, common::Rng rng, const EpisodeSpec& spec) {
  Impl& m = *impl_;
  if (scene.rooms.empty()) throw std::runtime_error("Episode: scene '" + scene.name + "' has no rooms");
  if (spec.max_steps <= 0) throw std::runtime_error("Episode: max_steps must be positive");
  // A failed reset leaves no half-built episode behind.
  m.world.reset();
  m.robot = m.human = nullptr;
  m.set_scene(scene);
  m.spec = spec;
  // Separate streams, so that giving the start does not shift the human's draws.
  m.place_robot_and_goal(rng.fork(1));
  // Box2D finds contacts only during a step, so a given start is checked here.
  const double clearance = distance_to_obstacles(m.scene, {m.start.x, m.start.y});
  if (clearance <= kRobotRadius_m || !point_in_polygon(m.scene.outline, {m.start.x, m.start.y})) {
    throw std::runtime_error("Episode: the robot's start (" + std::to_string(m.start.x) + ", " +
                             std::to_string(m.start.y) + ") overlaps a wall or furniture or is outside '" + m.scene.name + "'");
  }
  m.place_human(rng.fork(2));
  m.build_world();
  m.v_mps = m.omega_rps = 0.0;
  m.step = 0;
  m.term = Termination::none;
  m.hyaw = m.present && norm(m.hvel) > 0.05 ? std::atan2(m.hvel.y, m.hvel.x) : 0.0;
  if (m.present && m.hpath.size() >= 2) {
    const Vec2 d = m.hpath[1] - m.hpath[0];
    m.hyaw = std::atan2(d.y, d.x);
  }
}

StepResult Episode::step(Action command) {
  Impl& m = *impl_;
  if (!m.world) throw std::logic_error("Episode::step before reset");
  if (m.term != Termination::none) throw std::logic_error("Episode::step after the episode ended");
  const Action c = clip_action(command);
  const double alpha = 1.0 - std::exp(-kSubstep_s / kVelocityLag_s);
  const bool walking = m.mode == HumanMode::towards_robot || m.mode == HumanMode::random_walk;
  if (walking) m.refresh_near_edges();
  StepResult r;
  for (int k = 0; k < kPhysicsSubsteps; ++k) {
    m.v_mps += alpha * (c.v_mps - m.v_mps);
    m.omega_rps += alpha * (c.omega_rps - m.omega_rps);
    const float yaw = m.robot->GetAngle();
    m.robot->SetLinearVelocity(b2Vec2(static_cast<float>(m.v_mps * std::cos(yaw)),
                                      static_cast<float>(m.v_mps * std::sin(yaw))));
    m.robot->SetAngularVelocity(static_cast<float>(m.omega_rps));
    if (m.human != nullptr) {
      const double t_end = m.step * kControlDt_s + (k + 1) * kSubstep_s;
      const Vec2 before = m.hpos;
      m.advance_human(t_end);
      m.human->SetLinearVelocity(b2Vec2(static_cast<float>((m.hpos.x - before.x) / kSubstep_s),
                                        static_cast<float>((m.hpos.y - before.y) / kSubstep_s)));
    }
    m.world->Step(static_cast<float>(kSubstep_s), kVelocityIterations, kPositionIterations);
    if (m.human != nullptr) {
      // Box2D integrates in float; the ODE's position is the truth.
      m.human->SetTransform(b2Vec2(static_cast<float>(m.hpos.x), static_cast<float>(m.hpos.y)), 0.0f);
    }
    r.collided_with = m.robot_contacts();
    if (r.collided_with.kind != CollisionKind::none) break;
  }
  ++m.step;
  r.reward = m.spec.reward.demonstration_state_bonus;
  const Pose2 p = m.robot_pose();
  if (r.collided_with.kind != CollisionKind::none) {
    r.termination = Termination::collision;
    r.reward += m.spec.reward.collision;
  } else if (norm(Vec2{p.x, p.y} - m.goal) <= m.spec.goal_tolerance_m) {
    r.termination = Termination::goal;
    r.reward += m.spec.reward.goal;
  } else if (m.step >= m.spec.max_steps) {
    r.termination = Termination::timeout;
    r.reward += m.spec.reward.timeout;
  }
  m.term = r.termination;
  return r;
}

const Scene& Episode::scene() const { return impl_->scene; }
uint64_t Episode::scene_hash() const { return impl_->hash; }
const EpisodeSpec& Episode::spec() const { return impl_->spec; }
Pose2 Episode::start() const { return impl_->start; }
Vec2 Episode::goal() const { return impl_->goal; }
Pose2 Episode::robot_pose() const { return impl_->robot_pose(); }
Vec2 Episode::robot_velocity() const {
  if (impl_->robot == nullptr) throw std::logic_error("Episode: no episode (reset not called or failed)");
  const b2Vec2 v = impl_->robot->GetLinearVelocity();
  return {v.x, v.y};
}
Action Episode::robot_speed() const { return {impl_->v_mps, impl_->omega_rps}; }
Polar Episode::relative_goal() const { return relative_polar(robot_pose(), impl_->goal); }
HumanMode Episode::human_mode() const { return impl_->mode; }
bool Episode::human_present() const { return impl_->present; }
Vec2 Episode::human_position() const { return impl_->hpos; }
Vec2 Episode::human_velocity() const { return impl_->hvel; }
double Episode::human_yaw() const { return impl_->hyaw; }
double Episode::human_speed_mps() const { return impl_->hspeed; }
const std::vector<Vec2>& Episode::human_path() const { return impl_->hpath; }
int Episode::step_index() const { return impl_->step; }
double Episode::time_s() const { return impl_->step * kControlDt_s; }
Termination Episode::termination() const { return impl_->term; }
const OccupancyGrid& Episode::robot_grid() const { return impl_->robot_grid; }

}  // namespace world2d
