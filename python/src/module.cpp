// The Python module `qsc`: specs, synthesis with its sets as NumPy arrays over the grid of K, the
// certificate, the output files, controller tables (memoryless and memory L) and closed-loop runs.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "qsc/runtime/base/atomic_write.hpp"
#include "qsc/runtime/quantizer/quantizer.hpp"
#include "qsc/runtime/simulation/closed_loop.hpp"
#include "qsc/runtime/tables/memory_table.hpp"
#include "qsc/synth/model/memory_budget.hpp"
#include "qsc/synth/model/spec.hpp"
#include "qsc/synth/outputs/outputs.hpp"
#include "qsc/synth/outputs/report.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"
#include "stoppable.hpp"

namespace py = pybind11;

namespace qsc::python {
namespace {

using synth::CellIndex;

py::array_t<double> Doubles(const synth::RationalVector& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) a.mutable_at(i) = synth::ToDouble(v[i]);
  return a;
}

py::array_t<double> Doubles(const synth::RationalMatrix& rows, std::size_t columns) {
  py::array_t<double> a({static_cast<py::ssize_t>(rows.size()), static_cast<py::ssize_t>(columns)});
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t j = 0; j < columns; ++j) a.mutable_at(i, j) = synth::ToDouble(rows[i][j]);
  return a;
}

py::array_t<double> Doubles(const std::vector<double>& v) { return py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data()); }

py::tuple BoxArrays(const synth::Box& box) { return py::make_tuple(Doubles(box.lower), Doubles(box.upper)); }

// A spec from a path (str or os.PathLike) or from a dict, which is read as its JSON text (so a
// float is the number its shortest text names: 0.1 is 1/10). NumPy arrays and scalars in the dict
// are taken as the lists and numbers they hold (tolist()), so a float64 is read as a float is.
synth::Spec ReadSpec(const py::object& source, std::optional<unsigned> memory) {
  if (py::isinstance<synth::Spec>(source)) {
    synth::Spec spec = source.cast<synth::Spec>();
    if (memory) spec.memory = *memory;
    return spec;
  }
  if (py::isinstance<py::dict>(source)) {
    const py::cpp_function array_likes([](const py::object& value) -> py::object {
      if (py::hasattr(value, "tolist")) return value.attr("tolist")();
      throw py::type_error(std::string(py::str(py::type::of(value).attr("__name__"))) + " is not a number, list or dict");
    });
    const std::string text =
        py::module_::import("json").attr("dumps")(source, py::arg("default") = array_likes).cast<std::string>();
    return synth::ParseSpec(text, memory);
  }
  const std::string path = py::module_::import("os").attr("fspath")(source).cast<std::string>();
  return synth::ReadSpec(path, memory);
}

// A synthesis with the spec it was made for (the arrays and the files need both).
struct Result {
  synth::Spec spec;
  synth::SynthesisResult result;
  synth::Grid grid;  // the cells of K
};

std::vector<py::ssize_t> Shape(const synth::Grid& grid) {
  std::vector<py::ssize_t> shape;
  for (std::size_t i = 0; i < grid.dimension(); ++i) shape.push_back(grid.extent(i));
  return shape;
}

// A per-cell array over the K grid (C order: the last axis fastest, as the grid's ids).
template <typename T, typename F>
py::array_t<T> OverGrid(const synth::Grid& grid, F value) {
  py::array_t<T> a(Shape(grid));
  T* data = a.mutable_data();
  for (std::uint32_t id = 0; id < grid.size(); ++id) data[id] = value(id);
  return a;
}

py::array_t<bool> CellsIn(const Result& r, const synth::CellRange& range) {
  return OverGrid<bool>(r.grid, [&](std::uint32_t id) { return range.Contains(r.grid.Index(id)); });
}

py::array_t<bool> Invariant(const Result& r) {
  const synth::SynthesisResult& s = r.result;
  if (s.memory == 1) return OverGrid<bool>(r.grid, [&](std::uint32_t id) { return s.fixpoint.invariant[id] != 0; });
  std::vector<char> cells(r.grid.size(), 0);  // current cells of invariant nodes
  for (std::uint32_t v = 0; v < s.windows.node_count(); ++v)
    if (s.fixpoint.invariant[v]) cells[s.windows.cell[v]] = 1;
  return OverGrid<bool>(r.grid, [&](std::uint32_t id) { return cells[id] != 0; });
}

// Start nodes have their cells' grid ids, so at memory L the basin over cells is theirs.
py::array_t<bool> Basin(const Result& r) {
  return OverGrid<bool>(r.grid, [&](std::uint32_t id) { return r.result.fixpoint.basin[id] != 0; });
}

// An entry's input as the C header reports it: the alphabet index, or kAnyInput where none is
// required (`reach`, inside H); kOutside for no entry.
constexpr std::int32_t kOutside = -1, kAnyInput = -2;
std::int32_t Reported(std::int32_t input) { return input < 0 ? kAnyInput : input; }

// "Any input": the guarantee holds whatever is applied (reach, inside H).
struct AnyInput {};

// The emitted table's entry for K cell `id`: its input index (kOutside, kAnyInput) and its steps
// (-1: no entry or no bound).
std::pair<std::int32_t, std::int64_t> EntryOf(const Result& r, std::uint32_t id) {
  const synth::SynthesisResult& s = r.result;
  const CellIndex cell = r.grid.Index(id);
  std::pair<std::int32_t, std::int64_t> entry{kOutside, -1};
  if (s.memory == 1) {
    if (const std::size_t e = s.table.Find(cell); e != runtime::ControllerTable::kNotFound) {
      entry.first = Reported(s.table.input(e));
      if (const auto k = s.table.steps(e)) entry.second = *k;
    }
  } else if (const std::uint32_t node = s.memory_table.Start(cell); node != runtime::MemoryTable::kNone) {
    entry.first = Reported(s.memory_table.nodes[node].input);
    if (const auto k = s.memory_table.nodes[node].steps) entry.second = *k;
  }
  return entry;
}

// One field of EntryOf per K cell, as an array over the grid.
template <class T, class Field>
py::array_t<T> PerCell(const Result& r, Field field) {
  py::array_t<T> values(Shape(r.grid));
  for (std::uint32_t id = 0; id < r.grid.size(); ++id) values.mutable_data()[id] = field(EntryOf(r, id));
  return values;
}

// Face k (from the lower face of K's first cell) on axis i: o + (k − ½)Δ, exactly.
synth::Rational Face(const Result& r, std::size_t i, std::int64_t k) {
  return r.spec.offset[i] +
         (synth::Rational(synth::Integer(static_cast<long>(r.grid.range().lower[i] + k))) - synth::Rational(1, 2)) *
             r.spec.step[i];
}

// The faces of the K cells per axis: extent + 1 values, for plots (pcolormesh), each the double
// nearest the exact face.
py::list Edges(const Result& r) {
  py::list edges;
  for (std::size_t i = 0; i < r.grid.dimension(); ++i) {
    py::array_t<double> e(r.grid.extent(i) + 1);
    for (std::int64_t k = 0; k <= r.grid.extent(i); ++k) e.mutable_at(k) = synth::ToDouble(Face(r, i, k));
    edges.append(e);
  }
  return edges;
}

// The same faces exactly, as fractions.Fraction.
py::list EdgesExact(const Result& r) {
  const py::object fraction = py::module_::import("fractions").attr("Fraction");
  py::list edges;
  for (std::size_t i = 0; i < r.grid.dimension(); ++i) {
    py::list axis;
    for (std::int64_t k = 0; k <= r.grid.extent(i); ++k) axis.append(fraction(synth::ToString(Face(r, i, k))));
    edges.append(axis);
  }
  return edges;
}

py::dict CertificateDict(const synth::Certificate& c) {
  py::dict d;
  d["ok"] = c.ok;
  d["j_covered"] = c.j_covered;
  d["undecided"] = c.undecided;
  // None for both when nothing failed: Python code tests `if cert["failure"]:` alike for either.
  d["failure"] = c.failure.empty() ? py::object(py::none()) : py::object(py::str(c.failure));
  d["failing_cell"] = c.failing_cell;
  d["entries"] = c.entries;
  d["transitions"] = c.transitions;
  d["max_steps"] = c.max_steps;
  d["unbounded_entries"] = c.unbounded_entries;
  d["seconds"] = c.seconds;
  return d;
}

// A controller table of either kind, with its exact quantizer; a memory table also keeps the
// node it is in (step() moves it on).
class Controller {
 public:
  explicit Controller(std::variant<runtime::ControllerTable, runtime::MemoryTable> table)
      : table_(std::move(table)), quantizer_(runtime::Quantizer::FromTable(header())) {}

  const runtime::TableHeader& header() const {
    return std::visit([](const auto& t) -> const runtime::TableHeader& { return t; }, table_);
  }
  unsigned memory() const { return Memory() ? Memory()->memory : 1; }
  const std::variant<runtime::ControllerTable, runtime::MemoryTable>& table() const { return table_; }

  std::vector<std::int64_t> Cell(const std::vector<double>& x) const {
    CheckLength(x.size(), "x");
    for (double v : x)
      if (std::isnan(v)) throw py::value_error("x has a NaN coordinate: it is in no cell");
    return quantizer_.Cell(x);
  }

  // The alphabet index for a cell (memory L: of its start node), as qsc_lookup_cell of the C header.
  std::int32_t LookupCell(const std::vector<std::int64_t>& cell) const {
    CheckLength(cell.size(), "cell");
    if (const runtime::MemoryTable* m = Memory()) {
      const std::uint32_t node = m->Start(cell);
      return node == runtime::MemoryTable::kNone ? kOutside : Reported(m->nodes[node].input);
    }
    const auto& t = std::get<runtime::ControllerTable>(table_);
    const std::size_t e = t.Find(cell);
    return e == runtime::ControllerTable::kNotFound ? kOutside : Reported(t.input(e));
  }

  // An index as Python sees it: the input vector, ANY_INPUT, or None outside the table.
  py::object Input(std::int32_t index) const {
    if (index == kAnyInput) return py::module_::import("qsc").attr("ANY_INPUT");  // the one instance
    if (index < 0) return py::none();
    return Doubles(header().inputs[static_cast<std::size_t>(index)]);
  }

  // Row by row over an (N, n) array of states: their cells (N, n).
  py::array_t<std::int64_t> Cells(const py::array_t<double, py::array::c_style | py::array::forcecast>& states) const {
    const std::size_t n = header().step.size();
    if (states.ndim() != 2 || static_cast<std::size_t>(states.shape(1)) != n)
      throw py::value_error("states must be an (N, " + std::to_string(n) + ") array");
    const auto rows = static_cast<std::size_t>(states.shape(0));
    py::array_t<std::int64_t> cells({static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(n)});
    const double* x = states.data();
    std::int64_t* out = cells.mutable_data();
    for (std::size_t r = 0; r < rows; ++r) {
      const std::vector<std::int64_t> cell = Cell(std::vector<double>(x + r * n, x + (r + 1) * n));
      std::copy(cell.begin(), cell.end(), out + r * n);
    }
    return cells;
  }

  // Row by row over an (N, n) array of cells: their input indices (N), as LookupCell.
  py::array_t<std::int32_t> LookupCells(const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& cells) const {
    const std::size_t n = header().step.size();
    if (cells.ndim() != 2 || static_cast<std::size_t>(cells.shape(1)) != n)
      throw py::value_error("cells must be an (N, " + std::to_string(n) + ") array");
    const auto rows = static_cast<std::size_t>(cells.shape(0));
    py::array_t<std::int32_t> inputs(static_cast<py::ssize_t>(rows));
    const std::int64_t* c = cells.data();
    for (std::size_t r = 0; r < rows; ++r)
      inputs.mutable_at(static_cast<py::ssize_t>(r)) = LookupCell(std::vector<std::int64_t>(c + r * n, c + (r + 1) * n));
    return inputs;
  }

  // Memoryless, row by row over an (N, n) array of states: their input vectors (N, m), NaN where
  // the table has no entry or requires no input (lookup_cell tells the two apart).
  py::array_t<double> LookupStates(const py::array_t<double, py::array::c_style | py::array::forcecast>& states) const {
    if (Memory()) throw py::type_error("a memory controller keeps a state: use reset() and step(cell)");
    const py::array_t<std::int32_t> indices = LookupCells(Cells(states));
    const std::size_t m = header().inputs.empty() ? 0 : header().inputs.front().size();
    const auto rows = static_cast<std::size_t>(indices.shape(0));
    py::array_t<double> inputs({static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(m)});
    double* out = inputs.mutable_data();
    for (std::size_t r = 0; r < rows; ++r) {
      const std::int32_t index = indices.at(static_cast<py::ssize_t>(r));
      for (std::size_t j = 0; j < m; ++j)
        out[r * m + j] = index >= 0 ? header().inputs[static_cast<std::size_t>(index)][j] : std::nan("");
    }
    return inputs;
  }

  py::object Lookup(const std::vector<double>& x) const {
    if (Memory()) throw py::type_error("a memory controller keeps a state: use reset() and step(cell)");
    return Input(LookupCell(Cell(x)));
  }

  // Memory L: the input for the cell observed now, moving to the next node (after reset(), the
  // cell's start node). None when the cell leaves the controller's domain; reset() to start again.
  py::object Step(const std::vector<std::int64_t>& cell) {
    const runtime::MemoryTable* m = Memory();
    if (!m) throw py::type_error("a memoryless controller has no state: use lookup(x) or lookup_cell(cell)");
    CheckLength(cell.size(), "cell");
    if (lost_) return py::none();
    node_ = node_ == runtime::MemoryTable::kNone ? m->Start(cell) : m->Next(node_, cell);
    lost_ = node_ == runtime::MemoryTable::kNone;
    if (!observed_cells_.empty()) observed_inputs_.push_back(last_input_);
    observed_cells_.push_back(cell);
    if (observed_cells_.size() > m->memory) {
      observed_cells_.erase(observed_cells_.begin());
      observed_inputs_.erase(observed_inputs_.begin());
    }
    if (lost_) return py::none();
    last_input_ = Reported(m->nodes[node_].input);
    return Input(last_input_);
  }

  void Reset() {
    node_ = runtime::MemoryTable::kNone;
    lost_ = false;
    observed_cells_.clear();
    observed_inputs_.clear();
  }

  // The window observed since reset(), at most L cells: the node's window is the one it was first
  // reached by, whose knowledge contains this one's (the machine is sound for every window it merges).
  py::object Observed() const {
    if (!Memory() || observed_cells_.empty()) return py::none();
    py::dict d;
    d["cells"] = observed_cells_;
    d["inputs"] = observed_inputs_;
    return d;
  }

  py::object Node() const {
    if (!Memory() || node_ == runtime::MemoryTable::kNone) return py::none();
    const runtime::MemoryNode& node = Memory()->nodes[node_];
    py::dict d;
    const std::size_t n = header().step.size();
    py::list cells;
    for (std::size_t i = 0; i < node.cells.size(); i += n)
      cells.append(std::vector<std::int64_t>(node.cells.begin() + static_cast<long>(i), node.cells.begin() + static_cast<long>(i + n)));
    d["cells"] = cells;
    d["inputs"] = node.inputs;
    d["input"] = node.input;
    d["steps"] = node.steps;
    return d;
  }

 private:
  const runtime::MemoryTable* Memory() const { return std::get_if<runtime::MemoryTable>(&table_); }
  void CheckLength(std::size_t length, const char* what) const {
    if (length != header().step.size())
      throw py::value_error(std::string(what) + " has " + std::to_string(length) + " coordinates, the controller's grid " +
                            std::to_string(header().step.size()));
  }

  std::variant<runtime::ControllerTable, runtime::MemoryTable> table_;
  runtime::Quantizer quantizer_;
  std::uint32_t node_ = runtime::MemoryTable::kNone;
  bool lost_ = false;
  std::vector<std::vector<std::int64_t>> observed_cells_;  // the last (at most L) cells step() was given
  std::vector<std::int32_t> observed_inputs_;               // the input indices returned between them
  std::int32_t last_input_ = kOutside;
};

Controller ControllerOf(const Result& r) {
  if (r.result.memory > 1) return Controller(r.result.memory_table);
  return Controller(r.result.table);
}

py::dict SimulationDict(const runtime::SimulationResult& s) {
  py::dict d;
  d["memory"] = s.memory;
  d["trials"] = s.trials;
  d["steps"] = s.steps;
  d["from_corners"] = s.from_corners;
  d["from_lower_faces"] = s.from_lower_faces;
  d["from_random"] = s.from_random;
  d["skipped_outside_table"] = s.skipped_outside_table;
  d["violations"] = s.violations;
  d["numerical_artefacts"] = s.numerical_artefacts;
  d["certified_max_steps"] = s.certified_max_steps;
  d["max_steps_seen"] = s.max_steps_seen;
  auto states = [](const runtime::Trajectory& t) {
    const std::size_t n = t.states.empty() ? 0 : t.states[0].size();
    py::array_t<double> a({static_cast<py::ssize_t>(t.states.size()), static_cast<py::ssize_t>(n)});
    for (std::size_t i = 0; i < t.states.size(); ++i)
      for (std::size_t j = 0; j < n; ++j) a.mutable_at(i, j) = t.states[i][j];
    py::dict d;
    d["steps"] = t.steps;
    d["states"] = a;
    return d;
  };
  py::list trajectories;
  for (const runtime::Trajectory& t : s.trajectories) trajectories.append(states(t));
  d["trajectories"] = trajectories;
  if (s.first_violation) {
    py::dict v;
    v["trial"] = s.first_violation->trial;
    v["step"] = s.first_violation->step;
    v["what"] = s.first_violation->what;
    v["trajectory"] = states(s.first_violation->trajectory);
    d["first_violation"] = v;
  } else {
    d["first_violation"] = py::none();
  }
  return d;
}

// "$.cells[3].input: expected ..." -> "$.cells[3].input"; "" when the message names no path.
std::string PathOf(const std::string& message) {
  if (message.empty() || message[0] != '$') return "";
  return message.substr(0, message.find(": "));
}

}  // namespace
}  // namespace qsc::python

PYBIND11_MODULE(qsc, m) {
  using namespace qsc;
  using namespace qsc::python;
  m.doc() = "Exact symbolic control under given input and output quantization (qsc).";

  static py::exception<synth::SpecError> spec_error(m, "SpecError", PyExc_ValueError);
  static py::exception<synth::BudgetExceeded> budget_error(m, "BudgetExceeded", spec_error.ptr());
  static py::exception<runtime::TableError> table_error(m, "TableError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    auto raise = [](const py::object& type, const std::string& message, const std::string& path) {
      py::object error = type(message);
      error.attr("json_path") = path;
      PyErr_SetObject(type.ptr(), error.ptr());
    };
    try {
      if (p) std::rethrow_exception(p);
    } catch (const synth::BudgetExceeded& e) {
      raise(budget_error, e.what(), e.json_path());
    } catch (const synth::SpecError& e) {
      raise(spec_error, e.what(), e.json_path());
    } catch (const runtime::TableUnreadable& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    } catch (const runtime::TableError& e) {
      raise(table_error, e.what(), PathOf(e.what()));
    } catch (const synth::UnreadableInput& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    } catch (const runtime::OutputError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    }
  });

  py::class_<AnyInput>(m, "AnyInputType", "The type of ANY_INPUT.")
      .def("__repr__", [](const AnyInput&) { return std::string("qsc.ANY_INPUT"); });
  m.attr("ANY_INPUT") = py::cast(AnyInput{});

  // All classes first, so that every signature names them as Python does (qsc.Controller).
  py::class_<synth::Spec> spec_class(m, "Spec", "A validated problem spec (exact data; the arrays are nearest doubles).");
  py::class_<Result, std::shared_ptr<Result>> result_class(m, "Result",
                                                           "A synthesis: sets, inputs and steps as arrays over the K grid.");
  py::class_<Controller> controller_class(m, "Controller",
                                          "A controller table (memoryless or memory L) with its exact quantizer.");

  spec_class
      .def("__repr__", [](const synth::Spec& s) {
        return "qsc.Spec('" + s.name + "', n=" + std::to_string(s.n()) + ", m=" + std::to_string(s.m()) + ", " +
               std::to_string(s.inputs.size()) + " inputs, " + std::string(synth::ObjectiveName(s.objective)) +
               ", memory " + std::to_string(s.memory) + ")";
      })
      .def_readonly("name", &synth::Spec::name)
      .def_property_readonly("n", &synth::Spec::n, "state dimension")
      .def_property_readonly("m", &synth::Spec::m, "input dimension")
      .def_readonly("memory", &synth::Spec::memory, "output words of this many cells")
      .def_property_readonly("objective", [](const synth::Spec& s) { return std::string(synth::ObjectiveName(s.objective)); })
      .def_property_readonly("A", [](const synth::Spec& s) { return Doubles(s.A, s.n()); })
      .def_property_readonly("B", [](const synth::Spec& s) { return Doubles(s.B, s.m()); })
      .def_property_readonly("alphabet", [](const synth::Spec& s) { return Doubles(s.inputs, s.m()); },
                             "the inputs, one row each, in the order of the input indices")
      .def_property_readonly("step", [](const synth::Spec& s) { return Doubles(s.step); })
      .def_property_readonly("offset", [](const synth::Spec& s) { return Doubles(s.offset); })
      .def_property_readonly("K", [](const synth::Spec& s) { return BoxArrays(s.K); }, "(lower, upper)")
      .def_property_readonly("H", [](const synth::Spec& s) { return BoxArrays(s.H); }, "(lower, upper)")
      .def_property_readonly("J", [](const synth::Spec& s) { return BoxArrays(s.J); }, "(lower, upper)")
      .def_property_readonly("W", [](const synth::Spec& s) -> py::object {
        if (!s.disturbance) return py::none();
        return BoxArrays(*s.disturbance);
      }, "(lower, upper) of the disturbance, or None");

  m.def("read_spec", &ReadSpec, py::arg("source"), py::arg("memory") = py::none(),
        "Reads and validates a spec: a path, or a dict of the JSON format (docs/spec.md). Raises SpecError, "
        "whose json_path names the key at fault, or OSError.");

  result_class
      .def("__repr__", [](const Result& r) {
        const bool memory = r.result.memory > 1;
        const std::uint64_t basin = memory ? r.result.memory_summary.basin_nodes : r.result.table.size();
        const std::string certified = !r.result.certificate_checked ? "not yet"
                                      : r.result.certificate.solves_spec() ? "yes" : "no";
        return "qsc.Result('" + r.spec.name + "', memory " + std::to_string(r.result.memory) + ": " +
               (r.result.realizable ? "realizable" : "unrealizable") + ", basin of " + std::to_string(basin) +
               (memory ? " nodes" : " cells") + ", certified: " + certified + ")";
      })
      .def_property_readonly("spec", [](const Result& r) { return r.spec; })
      .def_property_readonly("memory", [](const Result& r) { return r.result.memory; })
      .def_property_readonly("realizable", [](const Result& r) { return r.result.realizable; },
                             "every J cell is in the basin")
      .def_property_readonly("verdict", [](const Result& r) { return synth::Verdict(r.result); })
      .def_property_readonly("certified", [](const Result& r) -> py::object {
        if (!r.result.certificate_checked) return py::none();
        return py::bool_(r.result.certificate.solves_spec());
      }, "None before certify(); then whether the certificate passed and the table covers J")
      .def_property_readonly("lower", [](const Result& r) { return r.grid.range().lower; },
                             "the cell index of element [0, ..., 0] of the arrays")
      .def_property_readonly("shape", [](const Result& r) { return py::tuple(py::cast(Shape(r.grid))); })
      .def_property_readonly("edges", &Edges,
                             "per axis, the faces of the K cells (shape[i] + 1 values) as the nearest doubles")
      .def_property_readonly("edges_exact", &EdgesExact,
                             "per axis, the faces of the K cells exactly, as lists of fractions.Fraction")
      .def_property_readonly("h", [](const Result& r) {
        return CellsIn(r, synth::InnerCells(r.spec.H, r.spec.step, r.spec.offset));
      }, "the cells inside H")
      .def_property_readonly("j", [](const Result& r) {
        return CellsIn(r, synth::OuterCells(r.spec.J, r.spec.step, r.spec.offset));
      }, "the cells that meet J")
      .def_property_readonly("invariant", &Invariant,
                             "the maximal controlled-invariant set in H (memory L: the current cells of its nodes)")
      .def_property_readonly("basin", &Basin, "the basin of the objective (memory L: cells whose start node is in it)")
      .def_property_readonly("inputs", [](const Result& r) { return PerCell<std::int32_t>(r, [](auto e) { return e.first; }); },
                             "the table's input index per cell (memory L: the start node's); -1 outside the table, "
                             "-2 where no input is required (reach, inside H)")
      .def_property_readonly("steps", [](const Result& r) { return PerCell<std::int64_t>(r, [](auto e) { return e.second; }); },
                             "the certified worst-case steps into H per cell, -1 without entry or bound")
      .def("certify", [](Result& r, const std::optional<double>& timeout) {
        RunStoppably("certify", timeout, [&](const StopCheck& check) { synth::CertifyTable(r.spec, r.result, check.Progress()); });
        return CertificateDict(r.result.certificate);
      }, py::arg("timeout") = py::none(),
           "Runs the independent certificate on the table; returns its findings (and sets `certified`). "
           "Ctrl-C raises KeyboardInterrupt, `timeout` seconds TimeoutError (the result is then left uncertified).")
      .def("write", [](const Result& r, const std::filesystem::path& dir) {
        py::gil_scoped_release release;
        return synth::WriteOutputs(r.spec, r.result, dir);
      }, py::arg("dir"),
           "Writes what qsc-synth synth writes, all or nothing (the controller files only if the certificate "
           "passed or was not run); returns the file names.")
      .def("controller", [](const Result& r) { return ControllerOf(r); }, "The emitted table as a Controller.");

  m.def("synthesize", [](const py::object& source, std::optional<unsigned> memory, unsigned threads,
                         const py::object& max_memory, const std::optional<double>& timeout) {
    auto r = std::make_shared<Result>();
    r->spec = ReadSpec(source, memory);
    synth::SynthesisOptions options;
    options.certify = false;
    options.abstraction.threads = threads;
    // As --max-memory: "512M", "8G", or a byte count; None: 75 % of this machine's memory.
    if (!max_memory.is_none()) {
      const std::string text = py::str(max_memory);
      try {
        options.abstraction.memory_budget = synth::ParseByteCount(text);
      } catch (const std::invalid_argument&) {
        throw py::value_error("max_memory " + text + ": expected a size such as \"512M\", \"8G\" or a byte count");
      }
    }
    r->result = RunStoppably("synthesize", timeout, [&](const StopCheck& check) {
      options.step_progress = check.Progress();
      options.abstraction.progress = [&check](std::uint64_t, std::uint64_t) { check.Check(); };
      options.phase = [&check](const std::string&) { check.Check(); };
      return synth::Synthesize(r->spec, options);
    });
    r->grid = synth::Grid(synth::InnerCells(r->spec.K, r->spec.step, r->spec.offset));
    return r;
  }, py::arg("spec"), py::arg("memory") = py::none(), py::arg("threads") = 2, py::arg("max_memory") = py::none(),
        py::arg("timeout") = py::none(),
        "Synthesizes the maximal controller (memory: output words of this many cells, default the spec's). "
        "max_memory as qsc-synth --max-memory (\"512M\"; None: 75 % of physical memory): beyond it BudgetExceeded. "
        "Ctrl-C raises KeyboardInterrupt, and after `timeout` seconds (None: no limit) TimeoutError. "
        "The certificate is not run: call certify().");

  controller_class
      .def("__repr__", [](const Controller& c) {
        const std::string size = std::visit(
            [](const auto& t) {
              if constexpr (std::is_same_v<std::decay_t<decltype(t)>, runtime::MemoryTable>)
                return "memory " + std::to_string(t.memory) + ", " + std::to_string(t.nodes.size()) + " nodes";
              else
                return "memoryless, " + std::to_string(t.size()) + " cells";
            },
            c.table());
        return "qsc.Controller('" + c.header().spec_name + "', " + size + ")";
      })
      .def_property_readonly("memory", &Controller::memory)
      .def_property_readonly("alphabet", [](const Controller& c) {
        const auto& h = c.header();
        py::list rows;
        for (std::size_t u = 0; u < h.inputs.size(); ++u) rows.append(Doubles(h.inputs[u]));
        return py::module_::import("numpy").attr("array")(rows);
      })
      .def_property_readonly("spec_name", [](const Controller& c) { return c.header().spec_name; })
      .def("cell", &Controller::Cell, py::arg("x"), "The cell of a state, decided exactly.")
      .def("cell", &Controller::Cells, py::arg("states"), "The cells of an (N, n) array of states: an (N, n) array.")
      .def("lookup_cell", &Controller::LookupCell, py::arg("cell"),
           "The input index of a cell (memory L: of its start node); -1 outside the table, -2 where no input "
           "is required (reach, inside H).")
      .def("lookup_cell", &Controller::LookupCells, py::arg("cells"),
           "The input indices of an (N, n) array of cells: an (N,) array (-1, -2 as for one cell).")
      .def("lookup", &Controller::Lookup, py::arg("x"),
           "Memoryless: the input vector for a state; ANY_INPUT where none is required; None outside the table.")
      .def("lookup", &Controller::LookupStates, py::arg("states"),
           "Memoryless: the input vectors of an (N, n) array of states, an (N, m) array; NaN rows outside the table "
           "and where no input is required.")
      .def("step", &Controller::Step, py::arg("cell"),
           "Memory L: the input vector for the cell observed now (or ANY_INPUT); None once the cell leaves the table.")
      .def("reset", &Controller::Reset, "Memory L: forget the window; the next step() starts afresh.")
      .def_property_readonly("node", &Controller::Node,
                             "Memory L: the current node's window (the one it was first reached by), or None")
      .def_property_readonly("observed", &Controller::Observed,
                             "Memory L: the window observed since reset() (cells, and the input indices returned "
                             "between them; -2 for ANY_INPUT), at most memory cells, or None");

  m.def("load_controller", [](const std::filesystem::path& path) { return Controller(runtime::ReadAnyController(path)); },
        py::arg("path"), "Reads controller.json or controller.qsct (memoryless or memory L). Raises TableError or OSError.");

  m.def("simulate", [](const py::object& source, const py::object& table, std::uint64_t trials, std::uint32_t steps,
                       std::uint64_t seed) {
    // A Controller, or the path of a table file (as the spec may be a path).
    const Controller controller = py::isinstance<Controller>(table)
                                      ? table.cast<Controller>()
                                      : Controller(runtime::ReadAnyController(
                                            py::module_::import("os").attr("fspath")(table).cast<std::string>()));
    const synth::Spec spec = ReadSpec(source, controller.memory());  // the table's memory, as qsc-run reads it
    const runtime::LinearSystem system = synth::ToRuntimeSystem(spec);
    runtime::SimulationOptions options;
    options.trials = trials;
    options.steps = steps;
    options.seed = seed;
    const auto warnings = std::visit([&](const auto& t) { return runtime::CheckTableFitsSystem(system, t); }, controller.table());
    for (const std::string& w : warnings)
      if (PyErr_WarnEx(PyExc_UserWarning, w.c_str(), 1) < 0) throw py::error_already_set();
    runtime::SimulationResult result;
    {
      py::gil_scoped_release release;
      result = std::visit(
          [&](const auto& t) {
            if constexpr (std::is_same_v<std::decay_t<decltype(t)>, runtime::MemoryTable>)
              return runtime::SimulateMemory(system, t, options);
            else
              return runtime::Simulate(system, t, options);
          },
          controller.table());
    }
    return SimulationDict(result);
  }, py::arg("spec"), py::arg("controller"), py::arg("trials") = 10000, py::arg("steps") = 0, py::arg("seed") = 1,
        "Closed-loop runs of a controller (a Controller, or the path of controller.json or .qsct) on the concrete "
        "system, as qsc-run simulate (steps 0: the certified largest steps + 20). Violations are confirmed by an "
        "exact replay.");
}
