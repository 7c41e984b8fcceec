#include "qsc/runtime/tables/table_binary.hpp"

#include <cstdint>
#include <limits>
#include <variant>

#include "qsc/runtime/tables/memory_table.hpp"
#include "qsct_format.hpp"

namespace qsc::runtime {
namespace {

using qsct::Reader;
using qsct::Writer;

void PutValue(Writer& w, std::uint64_t v, int width) {
  if (width == 2) {
    w.Put<std::uint16_t>(static_cast<std::uint16_t>(v));
  } else {
    w.Put<std::uint32_t>(static_cast<std::uint32_t>(v));
  }
}

std::uint64_t GetValue(Reader& r, int width, const char* what) {
  return width == 2 ? r.Get<std::uint16_t>(what) : r.Get<std::uint32_t>(what);
}

std::uint64_t AllOnes(int width) { return width == 2 ? 0xFFFFull : 0xFFFFFFFFull; }

}  // namespace

std::string ControllerBinary(const ControllerTable& table) {
  Writer w = qsct::BeginFile(qsct::kCellsVersion, table);
  const CellBox bounds = table.Bounds();
  for (std::int64_t v : bounds.lower) w.Put<std::int64_t>(v);
  for (std::int64_t v : bounds.upper) w.Put<std::int64_t>(v);
  const std::uint64_t box = bounds.cells;
  std::uint32_t max_steps = 0;
  for (std::size_t e = 0; e < table.size(); ++e) max_steps = std::max(max_steps, table.steps(e).value_or(0));
  const int width = table.inputs.size() + 2 < 0xFFFF && max_steps < 0xFFFF ? 2 : 4;
  const bool dense = box <= 4 * std::max<std::uint64_t>(table.size(), 1);
  w.Put<std::uint8_t>(dense ? 0 : 1);
  w.Put<std::uint8_t>(static_cast<std::uint8_t>(width));
  auto input_value = [&](std::size_t e) {
    return table.input(e) < 0 ? AllOnes(width) - 1 : static_cast<std::uint64_t>(table.input(e));
  };
  auto steps_value = [&](std::size_t e) { return table.steps(e) ? *table.steps(e) : AllOnes(width); };
  if (dense) {
    std::size_t next = 0;
    for (std::uint64_t id = 0; id < box; ++id) {
      if (next < table.size() && bounds.Id(table.cell(next)) == id) {
        PutValue(w, input_value(next), width);
        PutValue(w, steps_value(next), width);
        ++next;
      } else {
        PutValue(w, AllOnes(width), width);
        PutValue(w, AllOnes(width), width);
      }
    }
  } else {
    w.Put<std::uint64_t>(table.size());
    for (std::size_t e = 0; e < table.size(); ++e) {
      w.Put<std::uint64_t>(bounds.Id(table.cell(e)));
      PutValue(w, input_value(e), width);
      PutValue(w, steps_value(e), width);
    }
  }
  return qsct::EndFile(w);
}

ControllerTable ParseControllerBinary(std::string_view bytes) {
  ControllerTable t;
  Reader r = qsct::BeginRead(bytes, qsct::kCellsVersion, t);
  const std::size_t n = t.step.size();
  const std::uint64_t inputs = t.inputs.size();
  std::vector<std::int64_t> lower(n), upper(n);
  for (auto& v : lower) v = r.Get<std::int64_t>("lower");
  for (auto& v : upper) v = r.Get<std::int64_t>("upper");
  const std::uint8_t layout = r.Get<std::uint8_t>("layout");
  const int width = r.Get<std::uint8_t>("width");
  if (layout > 1 || (width != 2 && width != 4)) throw TableError("qsct: bad layout");
  std::vector<std::uint64_t> extent(n);
  std::uint64_t box = 1;
  bool empty = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (upper[i] < lower[i]) empty = true;
    extent[i] = empty ? 0 : static_cast<std::uint64_t>(upper[i]) - static_cast<std::uint64_t>(lower[i]) + 1;
    if (!empty && extent[i] == 0) throw TableError("qsct: box too large");
    if (extent[i] != 0 && box > std::numeric_limits<std::uint64_t>::max() / extent[i]) throw TableError("qsct: box too large");
    box *= extent[i];
  }
  std::vector<std::int64_t> cell(n);
  // Ids come in ascending order (checked for the sparse layout), so entries arrive sorted.
  auto add = [&](std::uint64_t id, std::uint64_t input, std::uint64_t steps) {
    if (input == AllOnes(width)) return;
    if (input != AllOnes(width) - 1 && input >= inputs) throw TableError("qsct: input index out of range");
    for (std::size_t i = n; i-- > 0;) {
      cell[i] = lower[i] + static_cast<std::int64_t>(id % extent[i]);
      id /= extent[i];
    }
    t.Add(cell, input == AllOnes(width) - 1 ? -1 : static_cast<std::int32_t>(input),
          steps != AllOnes(width) ? std::optional<std::uint32_t>(static_cast<std::uint32_t>(steps)) : std::nullopt);
  };
  if (layout == 0) {
    if (empty) box = 0;
    if (r.remaining() != box * 2 * static_cast<std::uint64_t>(width)) throw TableError("qsct: wrong size for a dense table");
    for (std::uint64_t id = 0; id < box; ++id) {
      const std::uint64_t input = GetValue(r, width, "table");
      add(id, input, GetValue(r, width, "table"));
    }
  } else {
    const std::uint64_t count = r.Get<std::uint64_t>("count");
    if (r.remaining() != count * (8 + 2 * static_cast<std::uint64_t>(width))) throw TableError("qsct: wrong size for a sparse table");
    std::uint64_t previous = 0;
    for (std::uint64_t k = 0; k < count; ++k) {
      const std::uint64_t id = r.Get<std::uint64_t>("id");
      if (id >= box || (k > 0 && id <= previous)) throw TableError("qsct: cell ids not ascending inside the box");
      previous = id;
      const std::uint64_t input = GetValue(r, width, "table");
      add(id, input, GetValue(r, width, "table"));
    }
  }
  CheckExactFields(t);
  return t;
}

ControllerTable ReadController(const std::filesystem::path& path) {
  auto table = ReadAnyController(path);
  if (std::holds_alternative<MemoryTable>(table))
    throw TableError("$.memory: a controller with memory " + std::to_string(std::get<MemoryTable>(table).memory) +
                     ", not a table of cells");
  return std::get<ControllerTable>(std::move(table));
}

}  // namespace qsc::runtime
