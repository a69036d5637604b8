#include "capsule/planner/sampling_planner.h"

#include <ompl/base/OptimizationObjective.h>
#include <ompl/base/Planner.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/spaces/DiscreteStateSpace.h>
#include <ompl/base/samplers/informed/RejectionInfSampler.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/informedtrees/ABITstar.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/prm/LazyPRMstar.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/geometric/planners/rrt/RRTsharp.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/geometric/planners/rrt/SORRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "capsule/formats/enum_names.h"
#include "capsule/planner/wheel_refine.h"
#include "polyline.h"

namespace capsule::planner {

using formats::Mode;

const char* const kDefaultSamplingPlanner = "bitstar";

namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNearGroundM = 3.0;
// Draws an informed sampler may make in one call (InformedRRT*'s own default, OMPL's
// numSampleAttempts_).
constexpr unsigned int kInformedDrawsPerCall = 100;
// Informed calls in a row that find no sample (kInformedDrawsPerCall draws each) after
// which the energy objective stops informing (EnergyObjective).
constexpr unsigned int kFailedInformedCallsToStop = 1000;

HybridState ToHybrid(const ob::State* s) {
  const auto* c = s->as<ob::CompoundState>();
  const auto* p = c->as<ob::RealVectorStateSpace::StateType>(0);
  const auto* m = c->as<ob::DiscreteStateSpace::StateType>(1);
  return {Eigen::Vector3d(p->values[0], p->values[1], p->values[2]), m->value == 0 ? Mode::kWheel : Mode::kAir};
}

void FromHybrid(const HybridState& h, ob::State* s) {
  auto* c = s->as<ob::CompoundState>();
  auto* p = c->as<ob::RealVectorStateSpace::StateType>(0);
  for (int a = 0; a < 3; ++a) p->values[a] = h.p_W[a];
  c->as<ob::DiscreteStateSpace::StateType>(1)->value = h.mode == Mode::kWheel ? 0 : 1;
}

class HybridSampler : public ob::StateSampler {
 public:
  HybridSampler(const ob::StateSpace* space, const HybridWorld& world, double air_fraction, double edge_fraction,
                std::uint32_t seed)
      : ob::StateSampler(space), world_(world), air_fraction_(air_fraction), edge_fraction_(edge_fraction) {
    rng_.setLocalSeed(seed);
    if (world.traversable().empty() || !world.options().roll) air_fraction_ = 1;
    if (!world.options().fly) air_fraction_ = 0;
    if (!world.options().roll || !world.options().fly || edge_fraction_ <= 0 || world.edges().empty()) edge_fraction_ = 0;
  }

  void sampleUniform(ob::State* state) override {
    if (pending_) {
      FromHybrid(*pending_, state);
      pending_.reset();
      return;
    }
    if (edge_fraction_ > 0 && rng_.uniform01() < edge_fraction_) {
      SampleEdgePair(state);
      return;
    }
    const auto& t = world_.traversable();
    if (rng_.uniform01() < air_fraction_) {
      const Eigen::Vector3d& lo = world_.lower_m();
      const Eigen::Vector3d& hi = world_.upper_m();
      // Half of the air samples within kNearGroundM above a traversable surface, where
      // take-offs, landings and hops over obstacles happen; the rest uniform in the box.
      if (!t.empty() && rng_.uniform01() < 0.5) {
        const maps::SurfaceId id = t[rng_.uniformInt(0, static_cast<int>(t.size()) - 1)];
        const auto col = world_.ground().ColumnOf(id);
        const double h = world_.ground().resolution_m() / 2;
        const double z = world_.ground().surface(id).height_m + rng_.uniformReal(0, kNearGroundM);
        FromHybrid({Eigen::Vector3d(world_.ground().ColumnX(col[0]) + rng_.uniformReal(-h, h),
                                    world_.ground().ColumnY(col[1]) + rng_.uniformReal(-h, h), std::min(z, hi.z())),
                    Mode::kAir},
                   state);
        return;
      }
      FromHybrid({Eigen::Vector3d(rng_.uniformReal(lo.x(), hi.x()), rng_.uniformReal(lo.y(), hi.y()),
                                  rng_.uniformReal(lo.z(), hi.z())),
                  Mode::kAir},
                 state);
      return;
    }
    const maps::SurfaceId id = t[rng_.uniformInt(0, static_cast<int>(t.size()) - 1)];
    const auto col = world_.ground().ColumnOf(id);
    const double h = world_.ground().resolution_m() / 2;
    const double x = world_.ground().ColumnX(col[0]) + rng_.uniformReal(-h, h);
    const double y = world_.ground().ColumnY(col[1]) + rng_.uniformReal(-h, h);
    FromHybrid(world_.WheelState(id, x, y), state);
  }

  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    const HybridState n = ToHybrid(near);
    Eigen::Vector3d d(rng_.uniformReal(-distance, distance), rng_.uniformReal(-distance, distance),
                      rng_.uniformReal(-distance, distance));
    Place(n, d, state);
  }

  void sampleGaussian(ob::State* state, const ob::State* mean, double std_dev) override {
    const HybridState n = ToHybrid(mean);
    Eigen::Vector3d d(rng_.gaussian(0, std_dev), rng_.gaussian(0, std_dev), rng_.gaussian(0, std_dev));
    Place(n, d, state);
  }

 private:
  // A take-off/landing pair at an edge (HybridWorld::edges): a wheel state on an edge
  // cell now and, at the next call, the air state at its take-off point T, half of the
  // time raised by up to kNearGroundM (a climb straight up beside a step or boulder);
  // with no take-off point there (beside a wall), a point up to kNearGroundM above the
  // cell (the validity checker rejects it when too close).
  // A take-off or landing there is then a vertical rise or descent plus a straight
  // flight, which independent samples almost never line up.
  void SampleEdgePair(ob::State* state) {
    const auto& e = world_.edges();
    const maps::SurfaceId id = e[rng_.uniformInt(0, static_cast<int>(e.size()) - 1)];
    const auto col = world_.ground().ColumnOf(id);
    const double h = world_.ground().resolution_m() / 2;
    const HybridState w = world_.WheelState(id, world_.ground().ColumnX(col[0]) + rng_.uniformReal(-h, h),
                                            world_.ground().ColumnY(col[1]) + rng_.uniformReal(-h, h));
    // Beside a wall there is no take-off point; the air above the cell still serves a
    // flight over the wall.
    const auto t = world_.TakeoffPoint(w);
    Eigen::Vector3d a = t.value_or(w.p_W);
    if (!t || rng_.uniform01() < 0.5) a.z() = std::min(a.z() + rng_.uniformReal(0, kNearGroundM), world_.upper_m().z());
    pending_ = HybridState{a, Mode::kAir};
    FromHybrid(w, state);
  }

  // The state displaced by d from n, in n's mode (a wheel state on the surface of the
  // new column nearest in height to n).
  void Place(const HybridState& n, const Eigen::Vector3d& d, ob::State* state) {
    if (n.mode == Mode::kAir) {
      FromHybrid({n.p_W + d, Mode::kAir}, state);
      return;
    }
    const double x = n.p_W.x() + d.x(), y = n.p_W.y() + d.y();
    std::optional<maps::SurfaceId> best;
    double best_dz = kInf;
    for (const maps::SurfaceId id : world_.ground().SurfacesAt(x, y)) {
      const maps::Surface& s = world_.ground().surface(id);
      const double dz = std::abs(s.height_m + world_.model().wheel_radius_m() - n.p_W.z());
      if (s.cell_class == maps::CellClass::kTraversable && dz < best_dz) {
        best_dz = dz;
        best = id;
      }
    }
    FromHybrid(best ? world_.WheelState(*best, x, y) : n, state);
  }

  const HybridWorld& world_;
  double air_fraction_;
  double edge_fraction_;
  std::optional<HybridState> pending_;  // the air half of an edge pair
};

class HybridSpace : public ob::CompoundStateSpace {
 public:
  HybridSpace(const HybridWorld& world, double air_fraction, double edge_fraction, std::uint32_t seed)
      : world_(world), air_fraction_(air_fraction), edge_fraction_(edge_fraction), seed_(seed) {
    setName("CapsuleHybrid");
    auto xyz = std::make_shared<ob::RealVectorStateSpace>(3);
    ob::RealVectorBounds bounds(3);
    for (int a = 0; a < 3; ++a) {
      bounds.setLow(a, world.lower_m()[a]);
      bounds.setHigh(a, world.upper_m()[a]);
    }
    xyz->setBounds(bounds);
    addSubspace(xyz, 1.0);
    addSubspace(std::make_shared<ob::DiscreteStateSpace>(0, 1), 1.0);
    lock();
  }

  void interpolate(const ob::State* from, const ob::State* to, double t, ob::State* state) const override {
    FromHybrid(world_.Interpolate(ToHybrid(from), ToHybrid(to), t), state);
  }
  // The geometry of a motion is the same both ways (HybridWorld::Interpolate); only
  // its cost is not (EnergyObjective::isSymmetric).
  bool hasSymmetricInterpolate() const override { return true; }

  ob::StateSamplerPtr allocDefaultStateSampler() const override {
    return std::make_shared<HybridSampler>(this, world_, air_fraction_, edge_fraction_, seed_ + samplers_++);
  }

 private:
  const HybridWorld& world_;
  double air_fraction_;
  double edge_fraction_;
  std::uint32_t seed_;
  mutable std::uint32_t samplers_ = 0;
};

class HybridValidity : public ob::StateValidityChecker {
 public:
  HybridValidity(const ob::SpaceInformationPtr& si, const HybridWorld& world)
      : ob::StateValidityChecker(si), world_(world) {}
  bool isValid(const ob::State* s) const override { return world_.Valid(ToHybrid(s)); }

 private:
  const HybridWorld& world_;
};

class HybridMotions : public ob::MotionValidator {
 public:
  HybridMotions(const ob::SpaceInformationPtr& si, const HybridWorld& world) : ob::MotionValidator(si), world_(world) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const bool ok = world_.Motion(ToHybrid(s1), ToHybrid(s2));
    (ok ? valid_ : invalid_)++;
    return ok;
  }
  // No partial motions: the last valid state is the start.
  bool checkMotion(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>& last_valid) const override {
    const bool ok = checkMotion(s1, s2);
    if (!ok) {
      if (last_valid.first) si_->copyState(last_valid.first, s1);
      last_valid.second = 0;
    }
    return ok;
  }

 private:
  const HybridWorld& world_;
};

// Whether the energy objective still informs the search; shared by the objective and
// its informed samplers.
struct Informing {
  bool on = true;
  unsigned int failed_in_a_row = 0;
};

// OMPL's rejection sampler with at most kInformedDrawsPerCall draws a call, counting the
// calls in a row that find nothing: after kFailedInformedCallsToStop of them the
// objective stops informing.
class CappedInfSampler : public ob::InformedSampler {
 public:
  CappedInfSampler(const ob::ProblemDefinitionPtr& pdef, unsigned int draws, std::shared_ptr<Informing> informing)
      : ob::InformedSampler(pdef, draws), rejection_(pdef, draws), informing_(std::move(informing)) {}
  bool sampleUniform(ob::State* state, const ob::Cost& max_cost) override {
    return Count(rejection_.sampleUniform(state, max_cost));
  }
  bool sampleUniform(ob::State* state, const ob::Cost& min_cost, const ob::Cost& max_cost) override {
    return Count(rejection_.sampleUniform(state, min_cost, max_cost));
  }
  bool hasInformedMeasure() const override { return rejection_.hasInformedMeasure(); }
  double getInformedMeasure(const ob::Cost& cost) const override { return rejection_.getInformedMeasure(cost); }

 private:
  bool Count(bool found) {
    informing_->failed_in_a_row = found ? 0 : informing_->failed_in_a_row + 1;
    if (informing_->failed_in_a_row >= kFailedInformedCallsToStop) informing_->on = false;
    return found;
  }

  ob::RejectionInfSampler rejection_;
  std::shared_ptr<Informing> informing_;
};

class EnergyObjective : public ob::OptimizationObjective {
 public:
  EnergyObjective(const ob::SpaceInformationPtr& si, const HybridWorld& world, const HybridState& goal)
      : ob::OptimizationObjective(si), world_(world), goal_(goal), informing_(std::make_shared<Informing>()) {
    description_ = "capsule energy (cost model)";
    setCostToGoHeuristic([this](const ob::State* s, const ob::Goal*) {
      return informing_->on ? ob::Cost(world_.LowerBound(ToHybrid(s), goal_)) : identityCost();
    });
  }
  ob::Cost stateCost(const ob::State*) const override { return identityCost(); }
  ob::Cost motionCost(const ob::State* s1, const ob::State* s2) const override {
    return ob::Cost(world_.MotionCost(ToHybrid(s1), ToHybrid(s2)));
  }
  ob::Cost motionCostHeuristic(const ob::State* s1, const ob::State* s2) const override {
    return informing_->on ? ob::Cost(world_.LowerBound(ToHybrid(s1), ToHybrid(s2))) : identityCost();
  }
  bool isSymmetric() const override { return false; }
  // Informed sampling by rejection (OMPL's default for an objective without a direct
  // sampler), capped at kInformedDrawsPerCall draws a call: BIT* and ABIT* ask for
  // UINT_MAX. When the informed set is empty or a vanishing share of the space (a short
  // straight roll: its first plan costs its own lower bound, or exceeds it by rounding),
  // no call finds a sample. BIT* ends a batch after twice as many failed calls as samples
  // it wanted, but OMPL's OrderedInfSampler (SORRT*) draws batches until one holds a
  // sample inside the set and never returns to the termination condition. So after
  // kFailedInformedCallsToStop failed calls in a row the objective stops informing: its
  // heuristics become zero (still lower bounds), every sample is inside the "informed"
  // set, and each planner goes on as its uninformed self until its time or iterations end
  // (deterministic: the count depends on the draws alone).
  ob::InformedSamplerPtr allocInformedStateSampler(const ob::ProblemDefinitionPtr& pdef,
                                                   unsigned int max_calls) const override {
    return std::make_shared<CappedInfSampler>(pdef, std::min(max_calls, kInformedDrawsPerCall), informing_);
  }

 private:
  const HybridWorld& world_;
  HybridState goal_;
  std::shared_ptr<Informing> informing_;
};

ob::PlannerPtr MakePlanner(const std::string& name, const ob::SpaceInformationPtr& si, double range_m) {
  if (name == "rrtstar" || name == "informed_rrtstar" || name == "sorrtstar") {
    std::shared_ptr<og::RRTstar> p;
    if (name == "rrtstar") p = std::make_shared<og::RRTstar>(si);
    if (name == "informed_rrtstar") p = std::make_shared<og::InformedRRTstar>(si);
    if (name == "sorrtstar") p = std::make_shared<og::SORRTstar>(si);
    if (range_m > 0) p->setRange(range_m);
    return p;
  }
  if (name == "rrtsharp") {
    auto p = std::make_shared<og::RRTsharp>(si);
    if (range_m > 0) p->setRange(range_m);
    return p;
  }
  // OMPL reserves the names BITstar/ABITstar for the r-disc variants; these are k-nearest.
  // Rewire factor 2 (OMPL's default 1.1): the edge-pair samples crowd the cells at
  // edges, whose k nearest neighbours would then all be crowd members; twice the
  // neighbours keep the crowd joined to the rest (incline_cliff J/J* over 8 seeds,
  // 40000 iterations: mean 0.914, worst 0.948 with factor 2, mean 1.069 with 1.1;
  // canyon over 6 seeds: mean 0.993, against 1.440 with 1.1 and 1.103 with 3).
  if (name == "bitstar") {
    auto p = std::make_shared<og::BITstar>(si, "kBITstar");
    p->setRewireFactor(2.0);
    return p;
  }
  if (name == "abitstar") {
    auto p = std::make_shared<og::ABITstar>(si, "kABITstar");
    p->setRewireFactor(2.0);
    return p;
  }
  if (name == "prmstar") return std::make_shared<og::PRMstar>(si);
  if (name == "lazyprmstar") return std::make_shared<og::LazyPRMstar>(si);
  std::string known;
  for (const auto& n : SamplingPlannerNames()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown planner '" + name + "' (known: lattice, " + known + ")");
}

void SeedOnce(std::uint32_t seed) {
  static std::once_flag once;
  std::call_once(once, [seed] {
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    ompl::RNG::setSeed(seed);
  });
}

}  // namespace

std::vector<std::string> SamplingPlannerNames() {
  return {"bitstar", "abitstar", "rrtstar", "informed_rrtstar", "sorrtstar", "rrtsharp", "prmstar", "lazyprmstar"};
}

bool IsSamplingPlanner(const std::string& name) {
  const auto names = SamplingPlannerNames();
  return std::find(names.begin(), names.end(), name) != names.end();
}

constexpr formats::EnumNames<SamplingStatus, 3> kSamplingStatusNames{{
    {SamplingStatus::kSolved, "solved"}, {SamplingStatus::kNoSolution, "no_solution"},
    {SamplingStatus::kInvalidPath, "invalid_path"}}};

const char* ToString(SamplingStatus status) { return formats::NameOf(kSamplingStatusNames, status, "?"); }

std::string SamplingResult::Summary() const {
  std::ostringstream os;
  os << planner << " " << ToString(status) << ": cost " << cost << " J, " << states.size() << " states, "
     << iterations << " iterations, " << time_s << " s";
  if (first_solution_s) os << ", first solution after " << *first_solution_s << " s";
  if (!message.empty()) os << " (" << message << ")";
  return os.str();
}

bool PathPieces(const HybridWorld& world, const std::vector<HybridState>& states, std::vector<MotionPiece>* pieces) {
  pieces->clear();
  std::vector<MotionPiece> raw;
  for (std::size_t k = 0; k + 1 < states.size(); ++k) {
    raw.clear();
    if (!world.Motion(states[k], states[k + 1], &raw)) return false;
    for (auto& p : raw) {
      const bool run = p.mode == Mode::kWheel || p.mode == Mode::kAir;
      if (run && !pieces->empty() && pieces->back().mode == p.mode) {
        auto& w = pieces->back().waypoints;
        w.insert(w.end(), p.waypoints.begin() + 1, p.waypoints.end());
      } else {
        pieces->push_back(std::move(p));
      }
    }
  }
  for (auto& p : *pieces) {
    std::vector<Eigen::Vector3d> w{p.waypoints.front()};
    for (std::size_t k = 1; k < p.waypoints.size(); ++k) {
      const Eigen::Vector3d& q = p.waypoints[k];
      if ((q - w.back()).norm() == 0) continue;
      AppendMergingCollinear(&w, q);
    }
    p.waypoints = std::move(w);
  }
  return true;
}

namespace {

// The OMPL problem over the hybrid world: the space, the checkers, start, goal, the
// energy objective and the configured planner.
struct OmplProblem {
  ob::ProblemDefinitionPtr pdef;
  ob::PlannerPtr planner;
};

OmplProblem SetUpProblem(const HybridWorld& world, const HybridState& start, const HybridState& goal,
                         const SamplingOptions& options) {
  auto space = std::make_shared<HybridSpace>(world, options.air_fraction, options.edge_fraction, options.seed);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker(std::make_shared<HybridValidity>(si, world));
  si->setMotionValidator(std::make_shared<HybridMotions>(si, world));
  si->setup();
  OmplProblem problem;
  problem.pdef = std::make_shared<ob::ProblemDefinition>(si);
  ob::ScopedState<> s(space), g(space);
  FromHybrid(start, s.get());
  FromHybrid(goal, g.get());
  problem.pdef->setStartAndGoalStates(s, g, 1e-6);
  problem.pdef->setOptimizationObjective(std::make_shared<EnergyObjective>(si, world, goal));
  problem.planner = MakePlanner(options.planner, si, options.range_m);
  for (const auto& [key, value] : options.planner_params) {
    if (!problem.planner->params().setParam(key, value)) {
      std::vector<std::string> names;
      problem.planner->params().getParamNames(names);
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
      throw std::invalid_argument("planner " + options.planner + ": cannot set parameter '" + key + "' to '" + value +
                                  "' (parameters: " + known + ")");
    }
  }
  problem.planner->setProblemDefinition(problem.pdef);
  problem.planner->setup();
  return problem;
}

// The wall clock since the solve began [s].
class Stopwatch {
 public:
  double operator()() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

 private:
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

// Runs the planner until the search's budget ends (time, iterations, or the cost to
// stop at), recording the best cost's history, the iterations and the time into
// `result`. Returns the planner's status; *stop_hit when the cost to stop at was reached.
ob::PlannerStatus Search(const OmplProblem& problem, const SamplingOptions& options, double search_time_s,
                         std::optional<std::uint64_t> search_iterations, const Stopwatch& elapsed,
                         SamplingResult* result, bool* stop_hit) {
  const auto& props = problem.planner->getPlannerProgressProperties();
  auto best_prop = props.end();
  for (auto it = props.begin(); it != props.end(); ++it) {
    if (it->first.rfind("best cost", 0) == 0) best_prop = it;
  }
  std::mutex mu;
  std::atomic<std::uint64_t> iterations{0};
  double best = kInf;
  double last_poll = -1, last_report = 0;
  auto poll = [&](double now) {
    if (best_prop == props.end()) return;
    double c = kInf;
    try {
      c = std::stod(best_prop->second());
    } catch (const std::exception&) {
      return;
    }
    if (c < best) {
      best = c;
      if (!result->first_solution_s) result->first_solution_s = now;
      result->history.emplace_back(now, c);
    }
  };
  const ob::PlannerTerminationCondition ptc([&] {
    const std::uint64_t n = ++iterations;
    std::lock_guard<std::mutex> lock(mu);
    const double now = elapsed();
    if (now - last_poll >= 1e-3) {
      poll(now);
      last_poll = now;
    }
    if (options.progress && now - last_report >= options.progress_every_s) {
      options.progress({now, best, n});
      last_report = now;
    }
    if (options.stop_at_cost && best <= *options.stop_at_cost) *stop_hit = true;
    return *stop_hit || now >= search_time_s || (search_iterations && n >= *search_iterations);
  });
  ob::PlannerStatus status = ob::PlannerStatus::UNKNOWN;
  try {
    status = problem.planner->solve(ptc);
  } catch (const std::exception& e) {
    result->message = std::string("OMPL: ") + e.what() + "; ";
  }
  result->time_s = elapsed();
  result->iterations = iterations.load();
  std::lock_guard<std::mutex> lock(mu);
  poll(result->time_s);
  return status;
}

// The solution path's states (its ends the exact start and goal) and their cost; false
// (with the message) when a motion of it fails the motion check.
bool TakePath(const HybridWorld& world, const HybridState& start, const HybridState& goal,
              const ob::ProblemDefinition& pdef, SamplingResult* result) {
  auto* path = pdef.getSolutionPath()->as<og::PathGeometric>();
  for (const ob::State* st : path->getStates()) result->states.push_back(ToHybrid(st));
  if (!result->states.empty() && (result->states.back().p_W - goal.p_W).norm() < 1e-5 &&
      result->states.back().mode == goal.mode) {
    result->states.back() = goal;
  }
  result->states.front() = start;
  result->cost = 0;
  for (std::size_t k = 0; k + 1 < result->states.size(); ++k) {
    if (!world.Motion(result->states[k], result->states[k + 1])) {
      result->status = SamplingStatus::kInvalidPath;
      std::ostringstream os;
      const HybridState& a = result->states[k];
      const HybridState& b = result->states[k + 1];
      os << "motion " << k << " of the returned path, " << ToString(a.mode) << " (" << a.p_W.transpose() << ") -> "
         << ToString(b.mode) << " (" << b.p_W.transpose() << "), fails the motion check";
      result->message = os.str();
      return false;
    }
    result->cost += world.MotionCost(result->states[k], result->states[k + 1]);
  }
  return true;
}

// The rest of the budget bends the path's wheel runs (RefineWheelRuns, wheel_refine.h);
// the bent path is kept when valid and cheaper.
void RefinePath(const HybridWorld& world, const SamplingOptions& options, double share, const Stopwatch& elapsed,
                SamplingResult* result) {
  WheelRefineOptions ro;
  if (options.iterations) ro.max_evaluations = std::max<std::uint64_t>(1, std::llround(*options.iterations * share));
  if (result->history.empty() || result->history.back().second > result->cost) {
    result->history.emplace_back(result->time_s, result->cost);
  }
  std::vector<HybridState> refined = result->states;
  result->refine_evaluations = RefineWheelRuns(world, &refined, ro, [&] { return elapsed() >= options.time_limit_s; });
  double cost = 0;
  bool valid = true;
  for (std::size_t k = 0; valid && k + 1 < refined.size(); ++k) {
    valid = world.Motion(refined[k], refined[k + 1]);
    cost += world.MotionCost(refined[k], refined[k + 1]);
  }
  result->refine_s = elapsed() - result->time_s;
  result->time_s = elapsed();
  if (valid && cost < result->cost) {
    result->search_cost = result->cost;
    result->states = std::move(refined);
    result->cost = cost;
    result->history.emplace_back(result->time_s, cost);
  }
}

}  // namespace

SamplingResult PlanSampling(const HybridWorld& world, const HybridState& start, const HybridState& goal,
                            const SamplingOptions& options) {
  SeedOnce(options.seed);
  SamplingResult result;
  result.planner = options.planner;
  if (!IsSamplingPlanner(options.planner)) MakePlanner(options.planner, nullptr, 0);
  if (!world.Valid(start)) throw std::invalid_argument("the start is not a valid state of the hybrid world");
  if (!world.Valid(goal)) throw std::invalid_argument("the goal is not a valid state of the hybrid world");
  const OmplProblem problem = SetUpProblem(world, start, goal, options);
  // The search's share of the budget; the rest refines its path (refine_share).
  const double share = std::clamp(options.refine_share, 0.0, 0.9);
  const double search_time_s = options.time_limit_s * (1 - share);
  std::optional<std::uint64_t> search_iterations;
  if (options.iterations) {
    search_iterations = std::max<std::uint64_t>(1, std::llround(*options.iterations * (1 - share)));
  }
  const Stopwatch elapsed;
  bool stop_hit = false;
  const ob::PlannerStatus status =
      Search(problem, options, search_time_s, search_iterations, elapsed, &result, &stop_hit);
  if (status != ob::PlannerStatus::EXACT_SOLUTION || !problem.pdef->hasExactSolution()) {
    std::ostringstream os;
    os << result.message << "no exact solution (" << status.asString() << ") after " << result.iterations
       << " iterations, " << result.time_s << " s";
    result.message = os.str();
    return result;
  }
  if (!TakePath(world, start, goal, *problem.pdef, &result)) return result;
  if (share > 0 && !stop_hit) RefinePath(world, options, share, elapsed, &result);
  result.status = SamplingStatus::kSolved;
  if (result.history.empty() || result.history.back().second > result.cost) {
    result.history.emplace_back(result.time_s, result.cost);
    if (!result.first_solution_s) result.first_solution_s = result.time_s;
  }
  return result;
}

}  // namespace capsule::planner
