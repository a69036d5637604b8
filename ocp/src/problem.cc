#include "capsule/ocp/problem.h"

#include <stdexcept>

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

void Problem::AddCost(std::unique_ptr<CostTerm> cost) { costs_.push_back(std::move(cost)); }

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

}  // namespace capsule::ocp
