// dynamics.cpp: the Simbody multibody system: planar mobilizers, wheel traction and penalty contact.
// Compiled with -UNDEBUG (see CMakeLists.txt): the Debian Simbody build is not NDEBUG-clean.
#include "augur/sim/dynamics.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <Simbody.h>

namespace augur::sim {
namespace {

constexpr double kGravity = 9.81;

// Wheel traction, lateral friction and contact for every robot, in one force element so that
// robot-robot contact sees all bodies at once. The order of the sums is that of the two-robot
// version (wheels of every body, then obstacles per body, then pairs), so one agent gives the
// same bits as before.
class RobotForces : public SimTK::Force::Custom::Implementation {
 public:
  RobotForces(std::vector<SimTK::MobilizedBody> bodies, const RobotParams& p, const World& world,
              const std::vector<double>* rim_speeds)
      : bodies_(std::move(bodies)),
        p_(p),
        segments_(world.segments()),
        circles_(world.circles()),
        rim_(rim_speeds),
        near_segments_(bodies_.size()),
        near_circles_(bodies_.size()),
        centre_(bodies_.size()),
        vel_(bodies_.size()) {
    for (std::size_t r = 0; r < bodies_.size(); ++r) {
      for (std::size_t i = 0; i < segments_.size(); ++i) near_segments_[r].push_back(i);
      for (std::size_t i = 0; i < circles_.size(); ++i) near_circles_[r].push_back(i);
    }
  }

  /// Broad phase, before each control interval: only the obstacles within `reach` of a body's
  /// centre (its radius plus how far it can move in the interval) can touch it. The others would
  /// add exact zeros, so leaving them out changes no bit of the result.
  void select_nearby(const std::vector<Vec2>& centres, double reach) {
    for (std::size_t r = 0; r < bodies_.size(); ++r) {
      near_segments_[r].clear();
      near_circles_[r].clear();
      for (std::size_t i = 0; i < segments_.size(); ++i)
        if (distance(segments_[i], centres[r]) < reach) near_segments_[r].push_back(i);
      for (std::size_t i = 0; i < circles_.size(); ++i)
        if (norm(centres[r] - circles_[i].center) - circles_[i].radius < reach)
          near_circles_[r].push_back(i);
    }
  }

  void calcForce(const SimTK::State& state, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                 SimTK::Vector_<SimTK::Vec3>& /*particle_forces*/, SimTK::Vector& /*mobility_forces*/) const override {
    const double f_max = p_.friction_coeff * p_.mass * kGravity / 2.0;
    const std::size_t n_bodies = bodies_.size();
    for (std::size_t r = 0; r < n_bodies; ++r) {
      const SimTK::MobilizedBody& body = bodies_[r];
      const SimTK::Transform& X = body.getBodyTransform(state);
      const SimTK::Vec3 fwd = X.R() * SimTK::Vec3(1, 0, 0);
      const SimTK::Vec3 left = X.R() * SimTK::Vec3(0, 1, 0);
      centre_[r] = {X.p()[0], X.p()[1]};
      const SimTK::Vec3 v0 = body.getBodyOriginVelocity(state);
      vel_[r] = {v0[0], v0[1]};
      for (int w = 0; w < 2; ++w) {  // w = 0 left, 1 right
        const SimTK::Vec3 station(0, w == 0 ? p_.track_width / 2 : -p_.track_width / 2, 0);
        const SimTK::Vec3 v = body.findStationVelocityInGround(state, station);
        const double v_long = SimTK::dot(v, fwd);
        const double v_lat = SimTK::dot(v, left);
        const double f_long = std::clamp(p_.traction_gain * ((*rim_)[2 * r + w] - v_long), -f_max, f_max);
        const double f_lat = std::clamp(-p_.lateral_gain * v_lat, -f_max, f_max);
        body.applyForceToBodyPoint(state, station, f_long * fwd + f_lat * left, body_forces);
      }
    }
    for (std::size_t r = 0; r < n_bodies; ++r) {
      Vec2 f{};
      for (const std::size_t i : near_segments_[r])
        f = f + contact(centre_[r], vel_[r], closest_point(segments_[i], centre_[r]));
      for (const std::size_t i : near_circles_[r]) {
        const Circle& c = circles_[i];
        const Vec2 d = centre_[r] - c.center;
        const double n = norm(d);
        if (n > 1e-9) f = f + contact(centre_[r], vel_[r], c.center + (c.radius / n) * d);
      }
      if (f.x != 0.0 || f.y != 0.0) push(state, r, f, body_forces);
    }
    // Robot-robot, every pair: the other body's nearest surface point, with their relative
    // velocity.
    for (std::size_t a = 0; a < n_bodies; ++a) {
      for (std::size_t b = a + 1; b < n_bodies; ++b) {
        const Vec2 d = centre_[b] - centre_[a];
        if (dot(d, d) >= 4.0 * p_.radius * p_.radius * (1.0 + 1e-9)) continue;  // apart: no contact
        const double n = norm(d);
        if (n > 1e-9 && n < 2 * p_.radius) {
          const Vec2 f = contact(centre_[b], vel_[b] - vel_[a], centre_[a] + (p_.radius / n) * d);
          push(state, b, f, body_forces);
          push(state, a, Vec2{-f.x, -f.y}, body_forces);
        }
      }
    }
  }

  SimTK::Real calcPotentialEnergy(const SimTK::State&) const override { return 0; }

 private:
  // Penalty force on a disc at `c` moving at `v` from the obstacle surface point `q` (Kelvin-Voigt,
  // never pulling).
  Vec2 contact(Vec2 c, Vec2 v, Vec2 q) const {
    const Vec2 d = c - q;
    const double dist = norm(d);
    if (dist >= p_.radius || dist < 1e-9) return {};
    const Vec2 normal = (1.0 / dist) * d;
    const double fn = p_.contact_stiffness * (p_.radius - dist) - p_.contact_damping * dot(v, normal);
    return fn > 0.0 ? fn * normal : Vec2{};
  }

  void push(const SimTK::State& state, std::size_t r, Vec2 f,
            SimTK::Vector_<SimTK::SpatialVec>& body_forces) const {
    bodies_[r].applyBodyForce(state, SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(f.x, f.y, 0)),
                              body_forces);
  }

  std::vector<SimTK::MobilizedBody> bodies_;
  RobotParams p_;
  std::vector<Segment> segments_;
  std::vector<Circle> circles_;
  const std::vector<double>* rim_;  // owned by RobotDynamics::Impl, which outlives the system
  std::vector<std::vector<std::size_t>> near_segments_,
      near_circles_;                        // per body, from select_nearby()
  mutable std::vector<Vec2> centre_, vel_;  // scratch, per body
};

}  // namespace

struct RobotDynamics::Impl {
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  std::vector<SimTK::MobilizedBody> bodies;
  std::vector<double> rim;              // left, right rim speed of robot 0, then robot 1, ...
  RobotForces* robot_forces = nullptr;  // owned by the Force::Custom, which the system owns
  std::unique_ptr<SimTK::RungeKuttaMersonIntegrator> integ;
  SimTK::State state;
  bool commands_changed = false;
  bool initialized = false;
  double radius = 0.0;
  std::vector<Vec2> centres;  // scratch for the broad phase
};

RobotDynamics::RobotDynamics(const World& world, const RobotParams& p, double accuracy, int agents)
    : impl_(std::make_unique<Impl>()) {
  const SimTK::MassProperties mass(p.mass, SimTK::Vec3(0), SimTK::UnitInertia::cylinderAlongZ(p.radius, 0.1));
  const SimTK::Body::Rigid body(mass);
  const int robots = 1 + std::max(1, agents);
  for (int r = 0; r < robots; ++r)
    impl_->bodies.push_back(SimTK::MobilizedBody::Planar(impl_->matter.Ground(), SimTK::Transform(),
                                                         body, SimTK::Transform()));
  impl_->rim.assign(2 * static_cast<std::size_t>(robots), 0.0);
  impl_->robot_forces = new RobotForces(impl_->bodies, p, world, &impl_->rim);
  SimTK::Force::Custom(impl_->forces, impl_->robot_forces);
  impl_->radius = p.radius;
  impl_->state = impl_->system.realizeTopology();
  impl_->integ = std::make_unique<SimTK::RungeKuttaMersonIntegrator>(impl_->system);
  impl_->integ->setAccuracy(accuracy);
  impl_->integ->setAllowInterpolation(false);
  impl_->integ->setMaximumStepSize(0.02);
  std::vector<Pose2> poses(static_cast<std::size_t>(robots));
  for (int r = 1; r < robots; ++r) poses[static_cast<std::size_t>(r)] = {2.0 * r, 0.0, 0.0};
  reset(poses);
}

RobotDynamics::~RobotDynamics() = default;

void RobotDynamics::reset(const Pose2& observer, const Pose2& agent) {
  reset(std::vector<Pose2>{observer, agent});
}

int RobotDynamics::agents() const {
  return static_cast<int>(impl_->bodies.size()) - 1;
}

void RobotDynamics::reset(const std::vector<Pose2>& poses) {
  const double t = impl_->initialized ? time() : 0.0;
  SimTK::State s = impl_->system.getDefaultState();
  s.setTime(t);
  for (std::size_t r = 0; r < impl_->bodies.size(); ++r) {
    impl_->bodies[r].setQToFitTransform(
        s, SimTK::Transform(SimTK::Rotation(poses[r].theta, SimTK::ZAxis), SimTK::Vec3(poses[r].x, poses[r].y, 0)));
    impl_->bodies[r].setUToFitVelocity(s, SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(0)));
  }
  std::fill(impl_->rim.begin(), impl_->rim.end(), 0.0);
  impl_->integ->initialize(s);
  impl_->initialized = true;
  impl_->commands_changed = false;
}

void RobotDynamics::set_rim_speeds(int robot, double left, double right) {
  impl_->rim[2 * static_cast<std::size_t>(robot)] = left;
  impl_->rim[2 * static_cast<std::size_t>(robot) + 1] = right;
  impl_->commands_changed = true;
}

void RobotDynamics::advance(double dt) {
  auto& integ = *impl_->integ;
  if (impl_->commands_changed) {
    integ.reinitialize(SimTK::Stage::Dynamics, false);
    impl_->commands_changed = false;
  }
  // Bodies move well under 2 m/s; 5 cm more covers the contact depth.
  impl_->centres.clear();
  for (std::size_t r = 0; r < impl_->bodies.size(); ++r) {
    const Pose2 p = pose(static_cast<int>(r));
    impl_->centres.push_back({p.x, p.y});
  }
  impl_->robot_forces->select_nearby(impl_->centres, impl_->radius + 0.05 + 2.0 * dt);
  const double target = integ.getTime() + dt;
  while (integ.getTime() < target - 1e-12) integ.stepTo(target);
}

double RobotDynamics::time() const { return impl_->integ->getTime(); }

Pose2 RobotDynamics::pose(int robot) const {
  const SimTK::State& s = impl_->integ->getState();
  impl_->system.realize(s, SimTK::Stage::Position);
  const SimTK::Transform& X = impl_->bodies[static_cast<std::size_t>(robot)].getBodyTransform(s);
  const SimTK::Vec3 x_axis = X.R() * SimTK::Vec3(1, 0, 0);
  return {X.p()[0], X.p()[1], std::atan2(x_axis[1], x_axis[0])};
}

Vec2 RobotDynamics::velocity(int robot) const {
  const SimTK::State& s = impl_->integ->getState();
  impl_->system.realize(s, SimTK::Stage::Velocity);
  const SimTK::Vec3 v = impl_->bodies[static_cast<std::size_t>(robot)].getBodyOriginVelocity(s);
  return {v[0], v[1]};
}

double RobotDynamics::yaw_rate(int robot) const {
  const SimTK::State& s = impl_->integ->getState();
  impl_->system.realize(s, SimTK::Stage::Velocity);
  return impl_->bodies[static_cast<std::size_t>(robot)].getBodyAngularVelocity(s)[2];
}

}  // namespace augur::sim
