// One libFuzzer harness per target (QSC_FUZZ_TARGET names it; see targets.hpp).

#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto run = [] {
    for (const qsc::fuzz::Target& t : qsc::fuzz::Targets())
      if (std::strcmp(t.name, QSC_FUZZ_TARGET) == 0) return t.run;
    std::abort();
  }();
  run({reinterpret_cast<const char*>(data), size});
  return 0;
}
