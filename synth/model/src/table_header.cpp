#include "qsc/synth/model/table_header.hpp"

namespace qsc::synth {

runtime::TableHeader TableHeaderOf(const Spec& spec) {
  runtime::TableHeader header;
  header.spec_name = spec.name;
  header.objective = std::string(ObjectiveName(spec.objective));
  for (std::size_t i = 0; i < spec.n(); ++i) {
    header.step.push_back(ToDouble(spec.step[i]));
    header.offset.push_back(ToDouble(spec.offset[i]));
    header.step_exact.push_back(ToString(spec.step[i]));
    header.offset_exact.push_back(ToString(spec.offset[i]));
  }
  for (const RationalVector& u : spec.inputs) {
    std::vector<double> value;
    std::vector<std::string> exact;
    for (const Rational& x : u) {
      value.push_back(ToDouble(x));
      exact.push_back(ToString(x));
    }
    header.inputs.push_back(std::move(value));
    header.inputs_exact.push_back(std::move(exact));
  }
  return header;
}

}  // namespace qsc::synth
