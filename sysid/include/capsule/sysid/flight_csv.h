// Reader of the flight-log CSV (docs/formats.md, "Flight-log CSV"): one header line of
// column names, then one row per control step; comma-separated, '.' decimal point, no
// quoting, `mode` as text. Columns are matched by name, so a converter may leave out the
// columns it does not have; a column group (gyro_x/y/z, q_w/x/y/z, motor1..N, ...) is all
// there or all absent. The motors and thrusts are numbered for any number of rotors
// (motor1_cmd .. motorN_cmd, thrust1_n .. thrustN_n). Only thrust cells may be empty
// (unknown thrust). With a column mapping (csv_column_map.h) another tool's CSV is read:
// its columns are renamed and converted as the mapping says, then checked the same way.
//
// Every cell is checked: a number that does not parse, NaN or infinity, a value outside
// its column's range, a time that does not increase, a quaternion whose norm is not 1
// (within 1e-3), an unknown mode, a row with the wrong number of cells: each is an error
// naming the file, line, column number and column name. Unknown columns are warnings.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "capsule/formats/input_error.h"
#include "capsule/sysid/csv_column_map.h"
#include "capsule/sysid/log_series.h"

namespace capsule::sysid {

// A CSV file that cannot be read; what() names file, line and column.
class FlightCsvError : public InputError {
 public:
  using InputError::InputError;
};

struct FlightCsv {
  std::string path;
  std::vector<std::string> columns;   // the recognised columns, in file order
  std::vector<std::string> warnings;  // unknown columns, left out
  std::size_t rows = 0;
  LogSeries series;                   // t_s as in the file
};

// The columns of the schema, in the documented order.
const std::vector<std::string>& FlightCsvColumns();

// `map`: another tool's columns (nullptr: the flight-log CSV's own). A mapped column the
// header lacks throws CsvColumnMapError naming the mapping's line.
FlightCsv ReadFlightCsv(const std::string& path, const CsvColumnMap* map = nullptr);
// The same from text already in memory; `source` names it in messages.
FlightCsv ParseFlightCsv(const std::string& text, const std::string& source, const CsvColumnMap* map = nullptr);

}  // namespace capsule::sysid
