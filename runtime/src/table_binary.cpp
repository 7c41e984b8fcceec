#include "qsc/runtime/table_binary.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <variant>

#include "qsc/runtime/memory_table.hpp"

namespace qsc::runtime {
namespace {

constexpr std::uint32_t kVersion = 1;

std::uint64_t Fnv1a(std::string_view bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

class Writer {
 public:
  template <class T>
  void Put(T value) {
    char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    out_.append(raw, sizeof(T));
  }
  void Text(const std::string& s) {
    Put<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
    out_ += s;
  }
  void Value(std::uint64_t v, int width) {
    if (width == 2) {
      Put<std::uint16_t>(static_cast<std::uint16_t>(v));
    } else {
      Put<std::uint32_t>(static_cast<std::uint32_t>(v));
    }
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}
  template <class T>
  T Get(const char* what) {
    if (bytes_.size() - at_ < sizeof(T)) throw TableError(std::string("qsct: truncated while reading ") + what);
    T value;
    std::memcpy(&value, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  std::string Text(const char* what) {
    const std::uint32_t length = Get<std::uint32_t>(what);
    if (bytes_.size() - at_ < length) throw TableError(std::string("qsct: bad text length in ") + what);
    std::string s(bytes_.substr(at_, length));
    at_ += length;
    return s;
  }
  std::uint64_t Value(int width, const char* what) {
    return width == 2 ? Get<std::uint16_t>(what) : Get<std::uint32_t>(what);
  }
  std::size_t remaining() const { return bytes_.size() - at_; }

 private:
  std::string_view bytes_;
  std::size_t at_ = 0;
};

std::uint64_t AllOnes(int width) { return width == 2 ? 0xFFFFull : 0xFFFFFFFFull; }

}  // namespace

std::string ControllerBinary(const ControllerTable& table) {
  const std::size_t n = table.step.size();
  const std::size_t m = table.inputs.empty() ? 0 : table.inputs[0].size();
  Writer w;
  w.bytes() = "QSCT";
  w.Put<std::uint32_t>(kVersion);
  w.Put<std::uint32_t>(static_cast<std::uint32_t>(n));
  w.Put<std::uint32_t>(static_cast<std::uint32_t>(m));
  w.Put<std::uint32_t>(static_cast<std::uint32_t>(table.inputs.size()));
  w.Text(table.spec_name);
  w.Text(table.objective);
  for (std::size_t i = 0; i < n; ++i) {
    w.Text(table.step_exact[i]);
    w.Put<double>(table.step[i]);
    w.Text(table.offset_exact[i]);
    w.Put<double>(table.offset[i]);
  }
  for (std::size_t u = 0; u < table.inputs.size(); ++u)
    for (std::size_t j = 0; j < m; ++j) {
      w.Text(table.inputs_exact[u][j]);
      w.Put<double>(table.inputs[u][j]);
    }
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
        w.Value(input_value(next), width);
        w.Value(steps_value(next), width);
        ++next;
      } else {
        w.Value(AllOnes(width), width);
        w.Value(AllOnes(width), width);
      }
    }
  } else {
    w.Put<std::uint64_t>(table.size());
    for (std::size_t e = 0; e < table.size(); ++e) {
      w.Put<std::uint64_t>(bounds.Id(table.cell(e)));
      w.Value(input_value(e), width);
      w.Value(steps_value(e), width);
    }
  }
  w.Put<std::uint64_t>(Fnv1a(w.bytes()));
  return std::move(w.bytes());
}

ControllerTable ParseControllerBinary(std::string_view bytes) {
  if (bytes.size() < 12 || bytes.substr(0, 4) != "QSCT") throw TableError("qsct: not a .qsct file (bad magic)");
  if (bytes.size() < 12) throw TableError("qsct: truncated");
  std::uint64_t stored;
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  if (Fnv1a(bytes.substr(0, bytes.size() - 8)) != stored) throw TableError("qsct: checksum mismatch (corrupted or truncated)");
  Reader r(bytes.substr(0, bytes.size() - 8));
  r.Get<std::uint32_t>("magic");
  if (const std::uint32_t version = r.Get<std::uint32_t>("version"); version != kVersion)
    throw TableError("qsct: unsupported version " + std::to_string(version));
  const std::uint32_t n = r.Get<std::uint32_t>("n"), m = r.Get<std::uint32_t>("m");
  const std::uint32_t inputs = r.Get<std::uint32_t>("inputs");
  if (n == 0 || n > 16 || m == 0 || m > 64 || inputs == 0 || inputs > (1u << 20))
    throw TableError("qsct: implausible dimensions");
  // Every component of the alphabet takes at least 12 bytes: refuse counts the file cannot hold
  // before allocating for them.
  if (r.remaining() < static_cast<std::uint64_t>(inputs) * m * 12 + static_cast<std::uint64_t>(n) * 40)
    throw TableError("qsct: truncated (fewer bytes than the dimensions need)");
  ControllerTable t;
  t.spec_name = r.Text("spec name");
  t.objective = r.Text("objective");
  for (std::uint32_t i = 0; i < n; ++i) {
    t.step_exact.push_back(r.Text("step"));
    t.step.push_back(r.Get<double>("step"));
    t.offset_exact.push_back(r.Text("offset"));
    t.offset.push_back(r.Get<double>("offset"));
    if (!(t.step.back() > 0) || !std::isfinite(t.step.back()) || !std::isfinite(t.offset.back()))
      throw TableError("qsct: grid step must be positive and finite");
  }
  t.inputs.assign(inputs, std::vector<double>(m));
  t.inputs_exact.assign(inputs, std::vector<std::string>(m));
  for (std::uint32_t u = 0; u < inputs; ++u)
    for (std::uint32_t j = 0; j < m; ++j) {
      t.inputs_exact[u][j] = r.Text("input");
      t.inputs[u][j] = r.Get<double>("input");
    }
  std::vector<std::int64_t> lower(n), upper(n);
  for (auto& v : lower) v = r.Get<std::int64_t>("lower");
  for (auto& v : upper) v = r.Get<std::int64_t>("upper");
  const std::uint8_t layout = r.Get<std::uint8_t>("layout");
  const int width = r.Get<std::uint8_t>("width");
  if (layout > 1 || (width != 2 && width != 4)) throw TableError("qsct: bad layout");
  std::vector<std::uint64_t> extent(n);
  std::uint64_t box = 1;
  bool empty = false;
  for (std::uint32_t i = 0; i < n; ++i) {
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
    for (std::uint32_t i = n; i-- > 0;) {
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
      const std::uint64_t input = r.Value(width, "table");
      add(id, input, r.Value(width, "table"));
    }
  } else {
    const std::uint64_t count = r.Get<std::uint64_t>("count");
    if (r.remaining() != count * (8 + 2 * static_cast<std::uint64_t>(width))) throw TableError("qsct: wrong size for a sparse table");
    std::uint64_t previous = 0;
    for (std::uint64_t k = 0; k < count; ++k) {
      const std::uint64_t id = r.Get<std::uint64_t>("id");
      if (id >= box || (k > 0 && id <= previous)) throw TableError("qsct: cell ids not ascending inside the box");
      previous = id;
      const std::uint64_t input = r.Value(width, "table");
      add(id, input, r.Value(width, "table"));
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
