// Classical fourth-order Runge-Kutta step for x_dot = f(x).
#pragma once

namespace capsule::dynamics {

template <class State, class Flow>
State Rk4Step(const State& x, double dt, const Flow& f) {
  const State k1 = f(x);
  const State k2 = f(State(x + 0.5 * dt * k1));
  const State k3 = f(State(x + 0.5 * dt * k2));
  const State k4 = f(State(x + dt * k3));
  return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace capsule::dynamics
