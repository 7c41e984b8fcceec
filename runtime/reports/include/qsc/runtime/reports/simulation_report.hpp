#pragma once
/// simulation.json and simulation.html for `qsc-run simulate`.

#include <string>

#include "qsc/runtime/simulation/closed_loop.hpp"

namespace qsc::runtime {

std::string SimulationJson(const LinearSystem& system, const ControllerTable& table, const SimulationResult& result);
std::string SimulationHtml(const LinearSystem& system, const ControllerTable& table, const SimulationResult& result);
/// The same for a memory table (`"memory": L`; the cell map shows its start nodes).
std::string SimulationJson(const LinearSystem& system, const MemoryTable& table, const SimulationResult& result);
std::string SimulationHtml(const LinearSystem& system, const MemoryTable& table, const SimulationResult& result);

}  // namespace qsc::runtime
