// The mission report: ONE self-contained HTML page (no scripts, no external files) that
// a person opens in a browser. Figures are embedded as base64 PNG data URIs (OpenSSL's
// EVP_EncodeBlock): the plan over the map by mode with take-off/landing marks and its
// side view (planner/plan_picture.h), and the time plots of the closed-loop flight
// (speed, altitude, thrust, tilt, pitch, power, cumulative energy by mode; gnuplot).
// Tables: the headline figures (energies of plan, optimizer and simulation, pure
// flight and pure rolling, the efficiencies of mission.h), simulated energy by onboard
// mode, the plan's segments and the planner's statistics, the optimizer's statistics
// per segment, the simulated tracking error and energy per segment, stage wall times,
// the files written.
#pragma once

#include <string>
#include <vector>

#include "capsule/mission/mission.h"

namespace capsule::mission {

// Base64 (RFC 4648, with padding) of `bytes`.
std::string Base64(const std::string& bytes);

// The page for `outcome`; figures are read from outcome.files (a missing figure is
// shown as a note in its place).
std::string ReportHtml(const MissionOutcome& outcome);

// Writes ReportHtml(outcome) to `path` atomically; throws formats::OutputError when it cannot.
void WriteReportHtml(const MissionOutcome& outcome, const std::string& path);

}  // namespace capsule::mission
