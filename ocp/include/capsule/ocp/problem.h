// A nonlinear program assembled from parts, in the manner of ifopt:
//
//   minimise    sum_c  cost_c(z)
//   subject to  g_lower <= [g_1(z); g_2(z); ...] <= g_upper,   z_lower <= z <= z_upper
//
// z is the concatenation of variable sets (each with its own bounds and initial guess),
// each constraint set g_i owns its rows, its sparsity pattern and its Jacobian block, and
// each cost term its gradient. Adding a constraint set touches none of the others.
// Variable sets are addressed by typed handles (VariableHandle), never by name.
// Nothing here knows Ipopt: solver.h hands a Problem to Ipopt through an adapter.
//
// Second derivatives: each part also declares the lower triangle (row >= col, global z
// columns) of its Hessian and adds its share of the Hessian of the Lagrangian,
//   H = sigma_f sum_c d2 cost_c / dz2 + sum_i sum_r lambda_{i,r} d2 g_{i,r} / dz2,
// so that Ipopt can use the exact Hessian; Problem merges the parts' patterns (entries
// declared by several parts are summed into one).
#pragma once

#include <Eigen/Core>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace capsule::ocp {

struct VariableHandle {
  int id;
};

// A contiguous block of decision variables.
struct VariableSet {
  std::string name;
  Eigen::VectorXd lower, upper, initial;  // same size
};

// Where each variable set starts in z (fixed once the constraints are added).
class Layout {
 public:
  int Offset(VariableHandle h) const { return offsets_.at(h.id); }
  int Size(VariableHandle h) const { return sizes_.at(h.id); }
  int total() const { return total_; }

 private:
  friend class Problem;
  std::vector<int> offsets_, sizes_;
  int total_ = 0;
};

// Read access to z by variable set.
class VariableView {
 public:
  VariableView(const Layout& layout, const double* z) : layout_(&layout), z_(z) {}
  Eigen::Map<const Eigen::VectorXd> operator()(VariableHandle h) const {
    return Eigen::Map<const Eigen::VectorXd>(z_ + layout_->Offset(h), layout_->Size(h));
  }
  const double* data() const { return z_; }
  const Layout& layout() const { return *layout_; }

 private:
  const Layout* layout_;
  const double* z_;
};

// One nonzero of a constraint set's Jacobian: row within the set, column in z.
struct JacobianEntry {
  int row;
  int col;
};

// One nonzero of a Hessian's lower triangle: row >= col, both global z indices.
struct HessianEntry {
  int row;
  int col;
};

// What a constraint row stands for, for failure reports.
struct RowInfo {
  std::string what;             // e.g. "clearance", "defect v_z"
  std::optional<int> knot;      // the knot it belongs to, if any
};

class ConstraintSet {
 public:
  virtual ~ConstraintSet() = default;
  virtual std::string name() const = 0;
  virtual int size() const = 0;
  virtual void Bounds(Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const = 0;
  virtual void Evaluate(const VariableView& z, Eigen::Ref<Eigen::VectorXd> g) const = 0;
  // The sparsity pattern; the same list, in the same order, on every call.
  virtual std::vector<JacobianEntry> Structure(const Layout& layout) const = 0;
  // Jacobian values in Structure() order.
  virtual void Jacobian(const VariableView& z, double* values) const = 0;
  virtual RowInfo Describe(int row) const = 0;
  // The lower triangle of sum_r lambda_r d2 g_r / dz2 (empty for a linear set), and its
  // values in that order given the set's multipliers lambda (size()).
  virtual std::vector<HessianEntry> HessianStructure(const Layout& layout) const = 0;
  virtual void Hessian(const VariableView& z, const double* lambda, double* values) const = 0;
};

class CostTerm {
 public:
  virtual ~CostTerm() = default;
  virtual std::string name() const = 0;
  virtual double Evaluate(const VariableView& z) const = 0;
  // Adds d cost / dz to `gradient` (size of z).
  virtual void AddGradient(const VariableView& z, Eigen::Ref<Eigen::VectorXd> gradient) const = 0;
  // The lower triangle of d2 cost / dz2 (empty for a linear cost), and its values in
  // that order times `factor`.
  virtual std::vector<HessianEntry> HessianStructure(const Layout& layout) const = 0;
  virtual void Hessian(const VariableView& z, double factor, double* values) const = 0;
};

class Problem {
 public:
  // Variables first, then constraints and costs (which refer to the handles).
  VariableHandle AddVariables(VariableSet set);
  void AddConstraints(std::unique_ptr<ConstraintSet> set);
  void AddCost(std::unique_ptr<CostTerm> cost);

  const Layout& layout() const { return layout_; }
  int num_variables() const { return layout_.total(); }
  int num_constraints() const { return num_constraints_; }
  int num_jacobian_nonzeros() const { return static_cast<int>(rows_.size()); }
  const std::vector<VariableSet>& variable_sets() const { return variables_; }
  const std::vector<std::unique_ptr<ConstraintSet>>& constraint_sets() const { return constraints_; }
  const std::vector<std::unique_ptr<CostTerm>>& cost_terms() const { return costs_; }
  // First row of constraint set i in g.
  int ConstraintOffset(int i) const { return constraint_offsets_.at(i); }

  void VariableBounds(double* lower, double* upper) const;
  void InitialGuess(double* z) const;
  void ConstraintBounds(double* lower, double* upper) const;
  double Cost(const double* z) const;
  void CostGradient(const double* z, double* gradient) const;
  void Constraints(const double* z, double* g) const;
  // Global (row, col) of every nonzero, in the order of JacobianValues.
  const std::vector<int>& jacobian_rows() const { return rows_; }
  const std::vector<int>& jacobian_cols() const { return cols_; }
  void JacobianValues(const double* z, double* values) const;
  // The Hessian of the Lagrangian, sigma_f d2 cost + sum lambda d2 g: the merged lower
  // triangle (fixed once the last part is added) and its values.
  int num_hessian_nonzeros() const;
  const std::vector<int>& hessian_rows() const;
  const std::vector<int>& hessian_cols() const;
  void HessianValues(const double* z, double objective_factor, const double* lambda, double* values) const;

  // Replaces the initial guess of one variable set (warm starts).
  void SetInitial(VariableHandle h, const Eigen::VectorXd& initial);

 private:
  Layout layout_;
  std::vector<VariableSet> variables_;
  std::vector<std::unique_ptr<ConstraintSet>> constraints_;
  std::vector<int> constraint_offsets_, structure_offsets_;
  std::vector<std::unique_ptr<CostTerm>> costs_;
  int num_constraints_ = 0;
  std::vector<int> rows_, cols_;
  // Hessian: merged pattern, and for each part (constraint sets, then costs) where each
  // of its entries goes in the merged list. Built on first use.
  void BuildHessian() const;
  mutable bool hessian_built_ = false;
  mutable std::vector<int> hessian_rows_, hessian_cols_;
  mutable std::vector<std::vector<int>> hessian_maps_;
  mutable std::vector<double> hessian_scratch_;
};

}  // namespace capsule::ocp
