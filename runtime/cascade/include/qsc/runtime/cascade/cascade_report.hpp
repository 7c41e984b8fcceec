#pragma once
/// What `qsc-run cascade` writes: cascade.json and cascade.html for a run, disturbance.json for a
/// measurement of W.

#include <string>
#include <vector>

#include "qsc/runtime/cascade/cascade.hpp"

namespace qsc::runtime::cascade {

std::string ControllerName(friction::ControllerKind kind);

std::string CascadeJson(const CascadeConfig& config, const Supervisor& supervisor, const CascadeResult& result);
std::string CascadeHtml(const CascadeConfig& config, const Supervisor& supervisor, const CascadeResult& result);
std::string DisturbanceJson(const CascadeConfig& config, const LinearSystem& system, const std::vector<Measurement>& measured);

}  // namespace qsc::runtime::cascade
