// The library API end to end: spec -> abstraction -> fixed points -> controller -> certificate,
// then the runtime side: quantize concrete states and look their inputs up in the table.

#include <iostream>

#include "qsc/runtime/quantizer/quantizer.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: synthesize_in_code SPEC\n";
    return 64;
  }
  try {
    const qsc::synth::Spec spec = qsc::synth::ReadSpec(argv[1]);
    const qsc::synth::SynthesisResult result = qsc::synth::Synthesize(spec);
    std::cout << "abstraction: " << result.abstraction.cell_count() << " cells, "
              << result.abstraction.transition_count() << " transitions\n"
              << "basin: " << result.table.size() << " cells, realizable: " << std::boolalpha
              << result.realizable << ", certified: " << result.certificate.ok << "\n";
    const auto quantizer = qsc::runtime::Quantizer::FromTable(result.table);
    // A few states along the diagonal of J: their cell, the table's input, the worst-case steps.
    for (double s : {-1.5, -0.6, 0.0, 0.125, 0.9, 1.5}) {
      std::vector<double> x(spec.n(), s);
      const auto cell = quantizer.Cell(x);
      const std::size_t entry = result.table.Find(cell);
      std::cout << "x = " << s << " (all coordinates) -> cell [";
      for (std::size_t i = 0; i < cell.size(); ++i) std::cout << (i ? ", " : "") << cell[i];
      std::cout << "] -> ";
      if (entry == qsc::runtime::ControllerTable::kNotFound || result.table.input(entry) < 0) {
        std::cout << "outside the basin\n";
        continue;
      }
      const auto steps = result.table.steps(entry);
      std::cout << "u = " << result.table.inputs[static_cast<std::size_t>(result.table.input(entry))][0]
                << ", in H within " << (steps ? std::to_string(*steps) : std::string("(unbounded)")) << " steps\n";
    }
    return result.realizable && result.certificate.ok ? 0 : 10;
  } catch (const std::exception& e) {
    std::cerr << "synthesize_in_code: " << e.what() << "\n";
    return 65;
  }
}
