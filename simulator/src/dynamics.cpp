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

// Wheel traction, lateral friction and contact for both robots, in one force element so that the
// robot-robot contact sees both bodies at once.
class RobotForces : public SimTK::Force::Custom::Implementation {
 public:
  RobotForces(std::array<SimTK::MobilizedBody, 2> bodies, const RobotParams& p, const World& world,
              const std::array<double, 4>* rim_speeds)
      : bodies_(bodies), p_(p), segments_(world.segments()), circles_(world.circles()), rim_(rim_speeds) {}

  void calcForce(const SimTK::State& state, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                 SimTK::Vector_<SimTK::Vec3>& /*particle_forces*/, SimTK::Vector& /*mobility_forces*/) const override {
    const double f_max = p_.friction_coeff * p_.mass * kGravity / 2.0;
    std::array<Vec2, 2> centre{};
    std::array<Vec2, 2> vel{};
    for (int r = 0; r < 2; ++r) {
      const SimTK::MobilizedBody& body = bodies_[r];
      const SimTK::Transform& X = body.getBodyTransform(state);
      const SimTK::Vec3 fwd = X.R() * SimTK::Vec3(1, 0, 0);
      const SimTK::Vec3 left = X.R() * SimTK::Vec3(0, 1, 0);
      centre[r] = {X.p()[0], X.p()[1]};
      const SimTK::Vec3 v0 = body.getBodyOriginVelocity(state);
      vel[r] = {v0[0], v0[1]};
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
    for (int r = 0; r < 2; ++r) {
      Vec2 f{};
      for (const auto& s : segments_) f = f + contact(centre[r], vel[r], closest_point(s, centre[r]));
      for (const auto& c : circles_) {
        const Vec2 d = centre[r] - c.center;
        const double n = norm(d);
        if (n > 1e-9) f = f + contact(centre[r], vel[r], c.center + (c.radius / n) * d);
      }
      if (f.x != 0.0 || f.y != 0.0) bodies_[r].applyBodyForce(state, SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(f.x, f.y, 0)), body_forces);
    }
    // Robot-robot: the other body's nearest surface point, with their relative velocity.
    const Vec2 d = centre[1] - centre[0];
    const double n = norm(d);
    if (n > 1e-9 && n < 2 * p_.radius) {
      const Vec2 f = contact(centre[1], vel[1] - vel[0], centre[0] + (p_.radius / n) * d);
      bodies_[1].applyBodyForce(state, SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(f.x, f.y, 0)), body_forces);
      bodies_[0].applyBodyForce(state, SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(-f.x, -f.y, 0)), body_forces);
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

  std::array<SimTK::MobilizedBody, 2> bodies_;
  RobotParams p_;
  std::vector<Segment> segments_;
  std::vector<Circle> circles_;
  const std::array<double, 4>* rim_;  // owned by RobotDynamics::Impl, which outlives the system
};

}  // namespace

struct RobotDynamics::Impl {
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  std::array<SimTK::MobilizedBody, 2> bodies;
  std::array<double, 4> rim{};  // left, right rim speed of robot 0, then robot 1
  std::unique_ptr<SimTK::RungeKuttaMersonIntegrator> integ;
  SimTK::State state;
  bool commands_changed = false;
  bool initialized = false;
};

RobotDynamics::RobotDynamics(const World& world, const RobotParams& p, double accuracy) : impl_(std::make_unique<Impl>()) {
  const SimTK::MassProperties mass(p.mass, SimTK::Vec3(0), SimTK::UnitInertia::cylinderAlongZ(p.radius, 0.1));
  const SimTK::Body::Rigid body(mass);
  for (int r = 0; r < 2; ++r)
    impl_->bodies[r] = SimTK::MobilizedBody::Planar(impl_->matter.Ground(), SimTK::Transform(), body, SimTK::Transform());
  SimTK::Force::Custom(impl_->forces, new RobotForces(impl_->bodies, p, world, &impl_->rim));
  impl_->state = impl_->system.realizeTopology();
  impl_->integ = std::make_unique<SimTK::RungeKuttaMersonIntegrator>(impl_->system);
  impl_->integ->setAccuracy(accuracy);
  impl_->integ->setAllowInterpolation(false);
  impl_->integ->setMaximumStepSize(0.02);
  reset({}, {2.0, 0.0, 0.0});
}

RobotDynamics::~RobotDynamics() = default;

void RobotDynamics::reset(const Pose2& observer, const Pose2& agent) {
  const double t = impl_->initialized ? time() : 0.0;
  SimTK::State s = impl_->system.getDefaultState();
  s.setTime(t);
  const std::array<Pose2, 2> poses{observer, agent};
  for (int r = 0; r < 2; ++r) {
    impl_->bodies[r].setQToFitTransform(
        s, SimTK::Transform(SimTK::Rotation(poses[r].theta, SimTK::ZAxis), SimTK::Vec3(poses[r].x, poses[r].y, 0)));
    impl_->bodies[r].setUToFitVelocity(s, SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(0)));
  }
  impl_->rim.fill(0.0);
  impl_->integ->initialize(s);
  impl_->initialized = true;
  impl_->commands_changed = false;
}

void RobotDynamics::set_rim_speeds(int robot, double left, double right) {
  impl_->rim[2 * robot] = left;
  impl_->rim[2 * robot + 1] = right;
  impl_->commands_changed = true;
}

void RobotDynamics::advance(double dt) {
  auto& integ = *impl_->integ;
  if (impl_->commands_changed) {
    integ.reinitialize(SimTK::Stage::Dynamics, false);
    impl_->commands_changed = false;
  }
  const double target = integ.getTime() + dt;
  while (integ.getTime() < target - 1e-12) integ.stepTo(target);
}

double RobotDynamics::time() const { return impl_->integ->getTime(); }

Pose2 RobotDynamics::pose(int robot) const {
  const SimTK::State& s = impl_->integ->getState();
  impl_->system.realize(s, SimTK::Stage::Position);
  const SimTK::Transform& X = impl_->bodies[robot].getBodyTransform(s);
  const SimTK::Vec3 x_axis = X.R() * SimTK::Vec3(1, 0, 0);
  return {X.p()[0], X.p()[1], std::atan2(x_axis[1], x_axis[0])};
}

Vec2 RobotDynamics::velocity(int robot) const {
  const SimTK::State& s = impl_->integ->getState();
  impl_->system.realize(s, SimTK::Stage::Velocity);
  const SimTK::Vec3 v = impl_->bodies[robot].getBodyOriginVelocity(s);
  return {v[0], v[1]};
}

double RobotDynamics::yaw_rate(int robot) const {
  const SimTK::State& s = impl_->integ->getState();
  impl_->system.realize(s, SimTK::Stage::Velocity);
  return impl_->bodies[robot].getBodyAngularVelocity(s)[2];
}

}  // namespace augur::sim
