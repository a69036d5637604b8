#include "capsule/ocp/problem.h"

#include <algorithm>
#include <map>
#include <stdexcept>
#include <utility>

namespace capsule::ocp {

VariableHandle Problem::AddVariables(VariableSet set) {
  if (!constraints_.empty() || !costs_.empty()) {
    throw std::logic_error("ocp::Problem: variable set '" + set.name + "' added after constraints or costs");
  }
  const auto n = set.initial.size();
  if (set.lower.size() != n || set.upper.size() != n) {
    throw std::logic_error("ocp::Problem: variable set '" + set.name + "' has bounds of another size");
  }
  const VariableHandle h{static_cast<int>(variables_.size())};
  layout_.offsets_.push_back(layout_.total_);
  layout_.sizes_.push_back(static_cast<int>(n));
  layout_.total_ += static_cast<int>(n);
  variables_.push_back(std::move(set));
  return h;
}

void Problem::AddConstraints(std::unique_ptr<ConstraintSet> set) {
  hessian_built_ = false;
  const std::vector<JacobianEntry> entries = set->Structure(layout_);
  structure_offsets_.push_back(static_cast<int>(rows_.size()));
  for (const auto& e : entries) {
    if (e.row < 0 || e.row >= set->size() || e.col < 0 || e.col >= layout_.total_) {
      throw std::logic_error("ocp::Problem: constraint set '" + set->name() + "' declares an entry out of range");
    }
    rows_.push_back(num_constraints_ + e.row);
    cols_.push_back(e.col);
  }
  constraint_offsets_.push_back(num_constraints_);
  num_constraints_ += set->size();
  constraints_.push_back(std::move(set));
}

void Problem::AddCost(std::unique_ptr<CostTerm> cost) {
  hessian_built_ = false;
  costs_.push_back(std::move(cost));
}

void Problem::VariableBounds(double* lower, double* upper) const {
  for (size_t i = 0; i < variables_.size(); ++i) {
    const int o = layout_.offsets_[i];
    Eigen::Map<Eigen::VectorXd>(lower + o, layout_.sizes_[i]) = variables_[i].lower;
    Eigen::Map<Eigen::VectorXd>(upper + o, layout_.sizes_[i]) = variables_[i].upper;
  }
}

void Problem::InitialGuess(double* z) const {
  for (size_t i = 0; i < variables_.size(); ++i) {
    Eigen::Map<Eigen::VectorXd>(z + layout_.offsets_[i], layout_.sizes_[i]) = variables_[i].initial;
  }
}

void Problem::SetInitial(VariableHandle h, const Eigen::VectorXd& initial) {
  if (initial.size() != layout_.Size(h)) throw std::logic_error("ocp::Problem::SetInitial: wrong size");
  variables_.at(h.id).initial = initial;
}

void Problem::ConstraintBounds(double* lower, double* upper) const {
  for (size_t i = 0; i < constraints_.size(); ++i) {
    const int n = constraints_[i]->size();
    constraints_[i]->Bounds(Eigen::Map<Eigen::VectorXd>(lower + constraint_offsets_[i], n),
                            Eigen::Map<Eigen::VectorXd>(upper + constraint_offsets_[i], n));
  }
}

double Problem::Cost(const double* z) const {
  const VariableView view(layout_, z);
  double sum = 0;
  for (const auto& c : costs_) sum += c->Evaluate(view);
  return sum;
}

void Problem::CostGradient(const double* z, double* gradient) const {
  const VariableView view(layout_, z);
  Eigen::Map<Eigen::VectorXd> g(gradient, layout_.total_);
  g.setZero();
  for (const auto& c : costs_) c->AddGradient(view, g);
}

void Problem::Constraints(const double* z, double* g) const {
  const VariableView view(layout_, z);
  for (size_t i = 0; i < constraints_.size(); ++i) {
    constraints_[i]->Evaluate(view, Eigen::Map<Eigen::VectorXd>(g + constraint_offsets_[i], constraints_[i]->size()));
  }
}

void Problem::JacobianValues(const double* z, double* values) const {
  const VariableView view(layout_, z);
  for (size_t i = 0; i < constraints_.size(); ++i) constraints_[i]->Jacobian(view, values + structure_offsets_[i]);
}

void Problem::BuildHessian() const {
  if (hessian_built_) return;
  std::vector<std::vector<HessianEntry>> parts;
  for (const auto& c : constraints_) parts.push_back(c->HessianStructure(layout_));
  for (const auto& c : costs_) parts.push_back(c->HessianStructure(layout_));
  std::map<std::pair<int, int>, int> index;
  hessian_rows_.clear();
  hessian_cols_.clear();
  hessian_maps_.assign(parts.size(), {});
  size_t largest = 0;
  for (size_t i = 0; i < parts.size(); ++i) {
    largest = std::max(largest, parts[i].size());
    for (const HessianEntry& e : parts[i]) {
      if (e.col < 0 || e.row < e.col || e.row >= layout_.total_) {
        throw std::logic_error("ocp::Problem: a Hessian entry outside the lower triangle of z");
      }
      const auto [it, added] = index.emplace(std::make_pair(e.row, e.col), static_cast<int>(hessian_rows_.size()));
      if (added) {
        hessian_rows_.push_back(e.row);
        hessian_cols_.push_back(e.col);
      }
      hessian_maps_[i].push_back(it->second);
    }
  }
  hessian_scratch_.resize(largest);
  hessian_built_ = true;
}

int Problem::num_hessian_nonzeros() const {
  BuildHessian();
  return static_cast<int>(hessian_rows_.size());
}
const std::vector<int>& Problem::hessian_rows() const {
  BuildHessian();
  return hessian_rows_;
}
const std::vector<int>& Problem::hessian_cols() const {
  BuildHessian();
  return hessian_cols_;
}

void Problem::HessianValues(const double* z, double objective_factor, const double* lambda, double* values) const {
  BuildHessian();
  const VariableView view(layout_, z);
  std::fill(values, values + hessian_rows_.size(), 0.0);
  auto scatter = [&](size_t part) {
    const std::vector<int>& map = hessian_maps_[part];
    for (size_t e = 0; e < map.size(); ++e) values[map[e]] += hessian_scratch_[e];
  };
  for (size_t i = 0; i < constraints_.size(); ++i) {
    if (hessian_maps_[i].empty()) continue;
    std::fill(hessian_scratch_.begin(), hessian_scratch_.begin() + hessian_maps_[i].size(), 0.0);
    constraints_[i]->Hessian(view, lambda + constraint_offsets_[i], hessian_scratch_.data());
    scatter(i);
  }
  for (size_t i = 0; i < costs_.size(); ++i) {
    const size_t part = constraints_.size() + i;
    if (hessian_maps_[part].empty() || objective_factor == 0) continue;
    std::fill(hessian_scratch_.begin(), hessian_scratch_.begin() + hessian_maps_[part].size(), 0.0);
    costs_[i]->Hessian(view, objective_factor, hessian_scratch_.data());
    scatter(part);
  }
}

}  // namespace capsule::ocp
