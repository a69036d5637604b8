#include "capsule/sysid/flight_csv.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string_view>

namespace capsule::sysid {
namespace {

struct Group {
  TimeSeries LogSeries::*member;  // nullptr: checked, not part of LogSeries
  std::vector<std::string> columns;  // of a numbered group (motors, thrusts): the first two
  double lo;
  double hi;
  bool allow_empty;
};

// PWM pulse widths (a mapped CSV's motors in us) are plausible up to this.
constexpr double kMaxPwmUs = 3000.0;

// Ranges are plausibility limits: a value outside is a unit or sign mistake, not a flight.
const std::vector<Group>& Groups() {
  static const std::vector<Group> kGroups = {
      {&LogSeries::gyro_rad_s, {"gyro_x_rad_s", "gyro_y_rad_s", "gyro_z_rad_s"}, -100.0, 100.0, false},
      {&LogSeries::accel_mps2, {"accel_x_mps2", "accel_y_mps2", "accel_z_mps2"}, -1000.0, 1000.0, false},
      {&LogSeries::attitude_wxyz, {"q_w", "q_x", "q_y", "q_z"}, -1.001, 1.001, false},
      {&LogSeries::position_m, {"x_m", "y_m", "z_m"}, -1e7, 1e7, false},
      {&LogSeries::velocity_mps, {"vx_mps", "vy_mps", "vz_mps"}, -1000.0, 1000.0, false},
      {&LogSeries::motor_cmd, {"motor1_cmd", "motor2_cmd"}, 0.0, 1.0, false},
      {&LogSeries::thrust_n, {"thrust1_n", "thrust2_n"}, 0.0, 1e4, true},
      {&LogSeries::servo_cmd_rad, {"servo1_cmd_rad", "servo2_cmd_rad"}, -7.0, 7.0, false},
      {&LogSeries::servo_rad, {"servo1_rad", "servo2_rad"}, -1e9, 1e9, false},
      {&LogSeries::servo_rate_rad_s, {"servo1_rate_rad_s", "servo2_rate_rad_s"}, -1e4, 1e4, false},
      {&LogSeries::wheel_cmd_rad_s, {"wheel1_cmd_rad_s", "wheel2_cmd_rad_s"}, -1e4, 1e4, false},
      {&LogSeries::battery_v, {"battery_v"}, 0.0, 1000.0, false},
      {&LogSeries::battery_a, {"battery_a"}, -1e4, 1e4, false},
      {nullptr, {"power_w"}, -1e7, 1e7, false},
  };
  return kGroups;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> SplitCells(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(Trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return cells;
}

// A numbered group's columns are prefix N suffix, N = 1, 2, ... (any number of rotors).
bool Numbered(const std::string& name, const char* prefix, const char* suffix, std::size_t* n) {
  const std::string p(prefix), s(suffix);
  if (name.size() <= p.size() + s.size() || name.compare(0, p.size(), p) != 0 ||
      name.compare(name.size() - s.size(), s.size(), s) != 0) {
    return false;
  }
  const std::string digits = name.substr(p.size(), name.size() - p.size() - s.size());
  if (digits.empty() || digits.size() > 3 || digits[0] == '0') return false;
  for (char c : digits) {
    if (c < '0' || c > '9') return false;
  }
  *n = static_cast<std::size_t>(std::stoul(digits));
  return true;
}

// Where a column sits: its group and component, or t_s / mode; a mapped column's value
// is to_si * (scale * cell + offset) (csv_column_map.h).
struct ColumnSlot {
  enum Kind { kTime, kMode, kValue } kind;
  std::size_t group = 0;
  std::size_t component = 0;
  double scale = 1.0;
  double offset = 0.0;
  double to_si = 1.0;
};

class Parser {
 public:
  Parser(const std::string& source, const CsvColumnMap* map) : source_(source), map_(map), groups_(Groups()) {}

  FlightCsv Parse(const std::string& text) {
    out_.path = source_;
    out_.series.source = source_;
    present_.assign(groups_.size(), 0);
    rows_of_group_.assign(groups_.size(), {});
    times_of_group_.assign(groups_.size(), {});
    if (map_ != nullptr && map_->motor_unit == robot::MotorCommandUnit::kPwmUs) {
      out_.series.motor_unit = robot::MotorCommandUnit::kPwmUs;
      groups_[GroupOf(&LogSeries::motor_cmd)].hi = kMaxPwmUs;
    }
    std::size_t line_no = 0;
    std::size_t pos = 0;
    bool header_done = false;
    while (pos <= text.size()) {
      std::size_t nl = text.find('\n', pos);
      if (nl == std::string::npos) nl = text.size();
      std::string_view line(text.data() + pos, nl - pos);
      pos = nl + 1;
      ++line_no;
      if (Trim(line).empty()) {
        if (pos > text.size() || OnlyBlankAfter(text, pos)) break;  // the end
        Fail(line_no, "empty line inside the file");
      }
      const auto cells = SplitCells(line);
      if (!header_done) {
        header_done = true;
        ReadHeader(cells, line_no);
      } else {
        ReadRow(cells, line_no);
      }
    }
    if (!header_done) Fail(1, "the file is empty (no header line)");
    out_.rows = t_s_.size();
    if (out_.rows == 0) Fail(2, "no data rows after the header");
    Finish();
    return std::move(out_);
  }

 private:
  static constexpr std::size_t kUnknown = static_cast<std::size_t>(-1);

  [[noreturn]] void Fail(std::size_t line, const std::string& what) const {
    throw FlightCsvError(source_ + ": line " + std::to_string(line) + ": " + what);
  }
  [[noreturn]] void FailCell(std::size_t line, std::size_t column, const std::string& name,
                             const std::string& what) const {
    throw FlightCsvError(source_ + ": line " + std::to_string(line) + ", column " + std::to_string(column) +
                         " (" + name + "): " + what);
  }

  // Empty lines at the very end are fine; in the middle they are an error.
  static bool OnlyBlankAfter(const std::string& text, std::size_t pos) {
    for (std::size_t i = pos; i < text.size(); ++i) {
      if (text[i] != '\n' && text[i] != '\r' && text[i] != ' ') return false;
    }
    return true;
  }

  std::size_t GroupOf(TimeSeries LogSeries::*member) const {
    for (std::size_t g = 0; g < groups_.size(); ++g) {
      if (groups_[g].member == member) return g;
    }
    return kUnknown;
  }

  // The motor and thrust groups get as many columns as the header's highest number.
  void SizeNumberedGroups(const std::vector<std::string>& targets) {
    const std::pair<TimeSeries LogSeries::*, std::pair<const char*, const char*>> numbered[] = {
        {&LogSeries::motor_cmd, {"motor", "_cmd"}}, {&LogSeries::thrust_n, {"thrust", "_n"}}};
    for (const auto& [member, affixes] : numbered) {
      std::size_t count = 0, n = 0;
      for (const auto& name : targets) {
        if (Numbered(name, affixes.first, affixes.second, &n)) count = std::max(count, n);
      }
      Group& group = groups_[GroupOf(member)];
      for (std::size_t i = group.columns.size() + 1; i <= count; ++i) {
        group.columns.push_back(affixes.first + std::to_string(i) + affixes.second);
      }
    }
  }

  // The slot of a header name: t_s, mode, a group's component, or unknown.
  ColumnSlot SlotOf(const std::string& name) {
    ColumnSlot slot{ColumnSlot::kValue, kUnknown, 0};
    if (name == "t_s") {
      slot.kind = ColumnSlot::kTime;
      has_time_ = true;
    } else if (name == "mode") {
      slot.kind = ColumnSlot::kMode;
      has_mode_ = true;
    } else {
      for (std::size_t g = 0; g < groups_.size(); ++g) {
        for (std::size_t k = 0; k < groups_[g].columns.size(); ++k) {
          if (groups_[g].columns[k] == name) {
            slot.group = g;
            slot.component = k;
            ++present_[g];
          }
        }
      }
    }
    return slot;
  }

  // The mapping's entry for a header name (nullptr: not mapped).
  const MappedColumn* Mapped(const std::string& name) const {
    for (const MappedColumn& c : map_->columns) {
      if (c.source == name) return &c;
    }
    return nullptr;
  }

  void ReadHeader(const std::vector<std::string_view>& cells, std::size_t line_no) {
    std::vector<std::string> targets;
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const std::string name(cells[c]);
      for (const auto& seen : names_) {
        if (seen == name) FailCell(line_no, c + 1, name, "column appears twice in the header");
      }
      names_.push_back(name);
      const MappedColumn* mapped = map_ != nullptr ? Mapped(name) : nullptr;
      targets.push_back(map_ == nullptr ? name : mapped != nullptr ? mapped->target : std::string());
    }
    if (map_ != nullptr) CheckMappedColumnsPresent();
    SizeNumberedGroups(targets);
    for (std::size_t c = 0; c < cells.size(); ++c) {
      ColumnSlot slot = SlotOf(targets[c]);
      if (slot.kind == ColumnSlot::kValue && slot.group == kUnknown) {
        out_.warnings.push_back(source_ + ": line 1, column " + std::to_string(c + 1) + ": unknown column '" +
                                names_[c] + "' ignored (" +
                                (map_ == nullptr ? "docs/formats.md lists the columns" : "not in " + map_->path) + ")");
      } else {
        out_.columns.push_back(names_[c]);
      }
      if (map_ != nullptr && slot.kind != ColumnSlot::kMode && (slot.kind == ColumnSlot::kTime || slot.group != kUnknown)) {
        const MappedColumn* mapped = Mapped(names_[c]);
        slot.scale = mapped->scale;
        slot.offset = mapped->offset;
        slot.to_si = mapped->to_si;
      }
      slots_.push_back(slot);
    }
    if (!has_time_) Fail(line_no, "missing column t_s (the header must name it)");
    for (std::size_t g = 0; g < groups_.size(); ++g) {
      const auto& group = groups_[g];
      if (present_[g] != 0 && present_[g] != static_cast<int>(group.columns.size())) {
        std::string missing;
        for (const auto& col : group.columns) {
          bool found = false;
          for (const auto& n : targets) found = found || n == col;
          if (!found) missing += (missing.empty() ? "" : ", ") + col;
        }
        Fail(line_no, "column group " + group.columns.front() + "... is incomplete: missing " + missing);
      }
    }
  }

  // Every column the mapping names is in the header; else the mapping's line is named.
  void CheckMappedColumnsPresent() const {
    for (const MappedColumn& c : map_->columns) {
      bool found = false;
      for (const auto& n : names_) found = found || n == c.source;
      if (!found) {
        std::string header;
        for (const auto& n : names_) header += (header.empty() ? "" : ", ") + n;
        throw CsvColumnMapError(map_->path + ": line " + std::to_string(c.line) + ": unknown column '" + c.source +
                                "': " + source_ + "'s header has " + header);
      }
    }
  }

  void ReadRow(const std::vector<std::string_view>& cells, std::size_t line_no) {
    if (cells.size() != slots_.size()) {
      Fail(line_no, std::to_string(cells.size()) + " cells, the header has " + std::to_string(slots_.size()));
    }
    std::vector<double> values(slots_.size(), 0.0);
    std::vector<bool> empty(slots_.size(), false);
    double t = 0.0;
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const ColumnSlot& slot = slots_[c];
      if (slot.kind == ColumnSlot::kValue && slot.group == kUnknown) continue;
      if (slot.kind == ColumnSlot::kMode) {
        modes_.push_back(Mode(cells[c], line_no, c));
        continue;
      }
      if (cells[c].empty()) {
        if (slot.kind == ColumnSlot::kValue && groups_[slot.group].allow_empty) {
          empty[c] = true;
          continue;
        }
        FailCell(line_no, c + 1, names_[c], "empty cell");
      }
      const double raw = Number(cells[c], line_no, c + 1, names_[c]);
      const double v = map_ == nullptr ? raw : slot.to_si * (slot.scale * raw + slot.offset);
      if (slot.kind == ColumnSlot::kTime) {
        if (!t_s_.empty() && !(v > t_s_.back())) {
          FailCell(line_no, c + 1, names_[c], "time " + std::string(cells[c]) + " does not increase");
        }
        t = v;
        continue;
      }
      const Group& g = groups_[slot.group];
      if (v < g.lo || v > g.hi) {
        std::ostringstream os;
        os << "value " << cells[c];
        if (map_ != nullptr) os << " (" << v << " as " << g.columns[slot.component] << ")";
        os << " outside [" << g.lo << ", " << g.hi << "]";
        FailCell(line_no, c + 1, names_[c], os.str());
      }
      values[c] = v;
    }
    t_s_.push_back(t);
    GatherGroups(values, empty, t, line_no);
  }

  double Mode(std::string_view cell, std::size_t line_no, std::size_t c) const {
    formats::Mode mode;
    if (!ParseLogMode(cell, &mode)) {
      FailCell(line_no, c + 1, names_[c],
               "unknown mode '" + std::string(cell) + "' (wheel, transition, takeoff, air, landing)");
    }
    return static_cast<double>(mode);
  }

  // A row's groups (its values and empty cells per cell position) into their series; a
  // thrust group with an empty cell is left out of this row.
  void GatherGroups(const std::vector<double>& values, const std::vector<bool>& empty, double t,
                    std::size_t line_no) {
    for (std::size_t g = 0; g < groups_.size(); ++g) {
      if (present_[g] == 0) continue;
      std::vector<double> comp(groups_[g].columns.size(), 0.0);
      bool any_empty = false;
      for (std::size_t c = 0; c < slots_.size(); ++c) {
        if (slots_[c].kind != ColumnSlot::kValue || slots_[c].group != g) continue;
        comp[slots_[c].component] = values[c];
        any_empty = any_empty || empty[c];
      }
      if (any_empty) continue;
      if (groups_[g].member == &LogSeries::attitude_wxyz) {
        const double n = std::sqrt(comp[0] * comp[0] + comp[1] * comp[1] + comp[2] * comp[2] + comp[3] * comp[3]);
        if (std::abs(n - 1.0) > 1e-3) {
          std::ostringstream os;
          os << "quaternion q_w..q_z has norm " << n << ", not 1";
          Fail(line_no, os.str());
        }
      }
      rows_of_group_[g].insert(rows_of_group_[g].end(), comp.begin(), comp.end());
      times_of_group_[g].push_back(t);
    }
  }

  // The gathered rows into the LogSeries.
  void Finish() {
    for (std::size_t g = 0; g < groups_.size(); ++g) {
      const Group& group = groups_[g];
      if (present_[g] == 0 || group.member == nullptr || times_of_group_[g].empty()) continue;
      TimeSeries& ts = out_.series.*group.member;
      ts.t_s = times_of_group_[g];
      const Eigen::Index dims = static_cast<Eigen::Index>(group.columns.size());
      ts.values = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          rows_of_group_[g].data(), static_cast<Eigen::Index>(ts.t_s.size()), dims);
      out_.series.notes.push_back(group.columns.front() + "...: CSV columns" +
                                  (map_ != nullptr ? " mapped by " + map_->path : std::string()));
    }
    if (has_mode_) {
      out_.series.mode.t_s = t_s_;
      out_.series.mode.values =
          Eigen::Map<const Eigen::VectorXd>(modes_.data(), static_cast<Eigen::Index>(modes_.size()));
    }
  }

  double Number(std::string_view cell, std::size_t line, std::size_t column, const std::string& name) const {
    std::string_view s = cell;
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    double v = 0.0;
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || ptr != s.data() + s.size()) {
      FailCell(line, column, name, "'" + std::string(cell) + "' is not a number");
    }
    if (!std::isfinite(v)) FailCell(line, column, name, "'" + std::string(cell) + "' is not a finite number");
    return v;
  }

  std::string source_;
  const CsvColumnMap* map_;    // nullptr: the flight-log CSV's own names
  std::vector<Group> groups_;  // Groups(), the numbered ones sized by the header
  FlightCsv out_;
  std::vector<ColumnSlot> slots_;  // per cell position; kValue with group == kUnknown: unknown
  std::vector<std::string> names_;
  std::vector<int> present_;       // per group: how many of its columns the header names
  std::vector<std::vector<double>> rows_of_group_;
  std::vector<std::vector<double>> times_of_group_;
  std::vector<double> t_s_;
  std::vector<double> modes_;
  bool has_time_ = false;
  bool has_mode_ = false;
};

}  // namespace

const std::vector<std::string>& FlightCsvColumns() {
  static const std::vector<std::string> kColumns = [] {
    std::vector<std::string> c = {"t_s", "mode"};
    for (const auto& g : Groups()) c.insert(c.end(), g.columns.begin(), g.columns.end());
    return c;
  }();
  return kColumns;
}

FlightCsv ParseFlightCsv(const std::string& text, const std::string& source, const CsvColumnMap* map) {
  return Parser(source, map).Parse(text);
}

FlightCsv ReadFlightCsv(const std::string& path, const CsvColumnMap* map) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FlightCsvError(path + ": cannot open the file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ParseFlightCsv(ss.str(), path, map);
}

}  // namespace capsule::sysid
