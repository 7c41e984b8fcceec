#pragma once
/// What every controller table carries of its spec, built from the spec alone: the engine, the
/// machine tables and the certificates all start their tables from it.

#include "qsc/runtime/tables/table.hpp"
#include "qsc/synth/model/spec.hpp"

namespace qsc::synth {

/// The spec's name, objective, grid and alphabet, as every table carries them.
runtime::TableHeader TableHeaderOf(const Spec& spec);

}  // namespace qsc::synth
