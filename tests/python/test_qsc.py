"""The Python module against independent computations: a scalar reference in exact fractions
(cells, images, fixed points and steps written here from docs/semantics.md), exact closed loops
driven by the module's controllers, and qsc-synth's own files."""
import json
import math
import os
import pathlib
import random
import signal
import subprocess
import sys
import time
from fractions import Fraction

import numpy as np
import pytest

import qsc

SOURCE = pathlib.Path(os.environ["QSC_SOURCE_DIR"])
SPECS = SOURCE / "specs"


def exact(value):
    return Fraction(str(value)) if not isinstance(value, str) else Fraction(value)


# --- A reference for scalar specs (n = m = 1), exact, written from the semantics alone. ---

class Scalar:
    def __init__(self, spec):
        s = spec["system"]
        self.a, self.b = exact(s["A"][0][0]), exact(s["B"][0][0])
        w = s.get("disturbance")
        self.w = (exact(w["lower"][0]), exact(w["upper"][0])) if w else (Fraction(0), Fraction(0))
        if "values" in spec["input"]:
            self.inputs = [exact(v[0]) for v in spec["input"]["values"]]
        else:
            u = spec["input"]["uniform"]
            step, lo, hi = exact(u["step"][0]), exact(u["lower"][0]), exact(u["upper"][0])
            self.inputs = [k * step for k in range(math.ceil(lo / step), math.floor(hi / step) + 1)]
        self.step = exact(spec["output"]["step"][0])
        self.offset = exact(spec["output"].get("offset", [0])[0])
        box = lambda b: (-exact(b["hypercube"]), exact(b["hypercube"])) if "hypercube" in b else (
            exact(b["lower"][0]), exact(b["upper"][0]))
        sets = spec["sets"]
        self.K, self.H = box(sets["K"]), box(sets["H"])
        self.J = box(sets["J"]) if "J" in sets else self.H
        self.k_cells = self.inner(self.K)
        self.h_cells = set(self.inner(self.H))
        self.j_cells = set(self.outer(self.J))

    def face(self, k):  # the lower face of cell k; the cell is [face(k), face(k + 1))
        return self.offset + (k - Fraction(1, 2)) * self.step

    def inner(self, box):
        return [k for k in range(math.floor((box[0] - self.offset) / self.step) - 1,
                                 math.ceil((box[1] - self.offset) / self.step) + 2)
                if self.face(k) >= box[0] and self.face(k + 1) <= box[1]]

    def outer(self, box):
        return [k for k in range(math.floor((box[0] - self.offset) / self.step) - 1,
                                 math.ceil((box[1] - self.offset) / self.step) + 2)
                if self.face(k) <= box[1] and self.face(k + 1) > box[0]]

    def cell(self, x):
        return math.floor((x - self.offset) / self.step + Fraction(1, 2))

    def image(self, k, u):
        """(low, low_closed, high, high_closed) of a·cell(k) + b·u + W."""
        l, r = self.face(k), self.face(k + 1)
        c = self.b * u
        if self.a > 0:
            return self.a * l + c + self.w[0], True, self.a * r + c + self.w[1], False
        if self.a < 0:
            return self.a * r + c + self.w[0], False, self.a * l + c + self.w[1], True
        return c + self.w[0], True, c + self.w[1], True

    def post(self, k, u):
        """The cells the image meets, and whether it leaves the union of the K cells."""
        lo, lc, hi, hc = self.image(k, u)
        met = []
        for j in range(self.cell(lo) - 1, self.cell(hi) + 2):
            cl, cr = self.face(j), self.face(j + 1)
            low, low_closed = (lo, lc) if lo > cl else (cl, True) if lo < cl else (lo, lc)
            high, high_closed = (hi, hc) if hi < cr else (cr, False)
            if low < high or (low == high and low_closed and high_closed):
                met.append(j)
        kl, kr = self.face(self.k_cells[0]), self.face(self.k_cells[-1] + 1)
        out = lo < kl or hi > kr or (hi == kr and hc)  # the union is [kl, kr)
        return met, out

    def solve(self, objective="practical_stability"):
        """Inv and the worst-case steps (optimal inputs) to Inv, or to H for `reach`; the basin is
        the set of ranked cells."""
        posts = {(k, i): self.post(k, u) for k in self.k_cells for i, u in enumerate(self.inputs)}
        cpre = lambda X: {k for k in self.k_cells if any(not posts[k, i][1] and set(posts[k, i][0]) <= X
                                                         for i in range(len(self.inputs)))}
        inv = set(self.h_cells) & set(self.k_cells)
        while True:
            nxt = inv & cpre(inv)
            if nxt == inv:
                break
            inv = nxt
        target = set(self.h_cells) & set(self.k_cells) if objective == "reach" else inv
        rank = {k: 0 for k in target}
        while True:
            new = {}
            for k in self.k_cells:
                if k in rank:
                    continue
                best = [1 + max(rank[j] for j in posts[k, i][0]) for i in range(len(self.inputs))
                        if not posts[k, i][1] and all(j in rank for j in posts[k, i][0])]
                if best:
                    new[k] = min(best)
            if not new:
                break
            rank.update(new)
        return inv, rank


SCALARS = {
    "unstable": json.loads((SPECS / "scalar_unstable.json").read_text()),
    "negative_disturbed": {
        "qsc": 1, "system": {"A": [["-3/2"]], "B": [[1]], "disturbance": {"lower": ["-1/10"], "upper": ["1/20"]}},
        "input": {"uniform": {"step": [0.5], "lower": [-3], "upper": [3]}},
        "output": {"step": ["1/3"], "offset": ["1/6"]},
        "sets": {"K": {"lower": [-2], "upper": ["2.1"]}, "H": {"hypercube": 0.7}, "J": {"hypercube": 1.3}}},
    "contracting_faces": {
        "qsc": 1, "system": {"A": [["1/2"]], "B": [["1/4"]]},
        "input": {"uniform": {"step": [1], "lower": [-2], "upper": [2]}},
        "output": {"step": ["1/4"]},
        "sets": {"K": {"hypercube": "1.125"}, "H": {"hypercube": "0.125"}}},
}


@pytest.mark.parametrize("name", sorted(SCALARS))
def test_sets_and_steps_agree_with_an_exact_scalar_reference(name):
    spec = SCALARS[name]
    ref = Scalar(spec)
    inv, rank = ref.solve()
    r = qsc.synthesize(spec, threads=1)
    assert r.shape == (len(ref.k_cells),)
    assert r.lower == [ref.k_cells[0]]
    cells = [ref.k_cells[0] + i for i in range(r.shape[0])]
    assert [k for k, v in zip(cells, r.invariant) if v] == sorted(inv)
    assert [k for k, v in zip(cells, r.basin) if v] == sorted(rank)
    assert [k for k, v in zip(cells, r.h) if v] == sorted(ref.h_cells)
    assert r.realizable == (ref.j_cells <= set(rank))
    for k, steps, u in zip(cells, r.steps, r.inputs):
        assert steps == rank.get(k, -1), f"cell {k}"
        assert (u >= 0) == (k in rank)
        if k in rank:  # the chosen input achieves the steps claimed
            met, out = ref.post(k, ref.inputs[u])
            assert not out and all(rank.get(j, math.inf) < steps or (steps == 0 and j in inv) for j in met)
    edges = r.edges[0]
    assert len(edges) == r.shape[0] + 1  # doubles next to the exact faces
    assert all(abs(Fraction(e) - ref.face(ref.k_cells[0] + i)) < Fraction(1, 10**12) for i, e in enumerate(edges))
    assert r.certify()["ok"] and r.certified == r.realizable


@pytest.mark.parametrize("values", [None, [[0]]])
def test_reach_inputs_inside_h_keep_the_basin_or_are_not_required(values):
    """reach: in H the table keeps the state in the basin when some input can (docs/semantics.md),
    and requires no input (-2, ANY_INPUT) where none can."""
    spec = {**SCALARS["unstable"], "synthesis": {"objective": "reach"}}
    if values:
        spec["input"] = {"values": values}
    ref = Scalar(spec)
    _, rank = ref.solve("reach")
    r = qsc.synthesize(spec)
    assert r.certify()["ok"]
    c = r.controller()
    cells = [ref.k_cells[0] + i for i in range(r.shape[0])]
    assert [k for k, v in zip(cells, r.basin) if v] == sorted(rank)
    keeps = lambda k, i: not ref.post(k, ref.inputs[i])[1] and all(j in rank for j in ref.post(k, ref.inputs[i])[0])
    not_required = 0
    for k, steps, u in zip(cells, r.steps, r.inputs):
        assert steps == rank.get(k, -1) and c.lookup_cell([k]) == u, f"cell {k}"
        if k not in rank:
            assert u == -1
        elif k in ref.h_cells and not any(keeps(k, i) for i in range(len(ref.inputs))):
            assert u == -2, f"cell {k}"
            assert c.lookup([float(ref.face(k))]) is qsc.ANY_INPUT
            not_required += 1
        else:
            assert u >= 0 and (keeps(k, u) if k in ref.h_cells else all(rank[j] < steps for j in ref.post(k, ref.inputs[u])[0]))
    assert (not_required > 0) == bool(values)  # the one-input alphabet cannot hold cells ±2
    assert repr(qsc.ANY_INPUT) == "qsc.ANY_INPUT" and c.lookup([2.2]) is None  # outside K
    with pytest.raises(ValueError):
        c.cell([float("nan")])


def test_a_memory_reach_machine_reaches_h_within_its_steps():
    spec = {**json.loads((SPECS / "memory_scalar.json").read_text()), "synthesis": {"memory": 2, "objective": "reach"}}
    ref = Scalar(spec)
    r = qsc.synthesize(spec)
    assert r.certify()["ok"] and r.realizable
    c = r.controller()
    rng = random.Random(2)
    reached = 0
    for x0 in initial_states(ref, 100, rng):
        c.reset()
        x, in_h = x0, False
        for _ in range(int(r.steps[ref.cell(x0) - r.lower[0]]) + 1):
            in_h = in_h or ref.H[0] <= x <= ref.H[1]
            u = c.step([ref.cell(x)])
            assert u is not None, f"left the table at {x}"
            if u is qsc.ANY_INPUT:
                assert ref.H[0] <= x <= ref.H[1], f"no input required at {x}, outside H"
                break
            x = ref.a * x + ref.b * Fraction(u[0])
        assert in_h, f"from {x0}: H not reached within the certified steps"
        reached += 1
    assert reached > 50


def test_memory_arguments_out_of_range_are_spec_errors():
    for memory in (0, 9):
        with pytest.raises(qsc.SpecError) as e:
            qsc.synthesize(SPECS / "scalar_unstable.json", memory=memory)
        assert e.value.json_path == "$.synthesis.memory"


def test_simulate_reads_the_spec_at_the_tables_memory(tmp_path):
    # Its H holds no complete cell: at its own memory 1 the spec is refused, at memory 2 it runs.
    spec = {"qsc": 1, "system": {"A": [[2]], "B": [[1]]},
            "input": {"uniform": {"step": [0.5], "lower": [-3], "upper": [3]}},
            "output": {"step": [1]}, "sets": {"K": {"hypercube": 2.5}, "H": {"hypercube": 0.4}, "J": {"hypercube": 0.3}}}
    with pytest.raises(qsc.SpecError):
        qsc.read_spec(spec)
    r = qsc.synthesize(spec, memory=2)
    s = qsc.simulate(spec, r.controller(), trials=50)
    assert s["memory"] == 2 and s["trials"] + s["skipped_outside_table"] > 0
    with pytest.raises(OSError):
        r.write(SPECS / "scalar_unstable.json")  # a file, not a directory


def run_exact(ref, choose, x0, steps, rng):
    """An exact closed loop; `choose(cell)` gives an input vector or None. Returns the states."""
    x, seen = x0, []
    for _ in range(steps):
        k = ref.cell(x)
        seen.append(x)
        u = choose(k)
        assert u is not None, f"no input at cell {k}"
        w = rng.choice(ref.w) if rng.random() < 0.5 else ref.w[0] + (ref.w[1] - ref.w[0]) * Fraction(rng.randrange(101), 100)
        x = ref.a * x + ref.b * Fraction(u[0]) + w
    return seen


def initial_states(ref, count, rng):
    lo, hi = ref.J
    states = [lo, hi] + [lo + (hi - lo) * Fraction(rng.randrange(10**6), 10**6) for _ in range(count)]
    return [x for x in states if ref.K[0] <= x <= ref.K[1]]


def check_run(ref, states, steps_of_start):
    """Stays in the K cells; in the H box from the start's certified steps on (at memory L a state
    may be in H while its cell is not inside H)."""
    assert all(ref.cell(x) in ref.k_cells for x in states), "left K"
    assert all(ref.H[0] <= x <= ref.H[1] for x in states[steps_of_start:]), "outside H after the certified steps"


def test_memoryless_controller_keeps_its_promise_in_exact_closed_loops(tmp_path):
    spec = SCALARS["negative_disturbed"]
    ref = Scalar(spec)
    r = qsc.synthesize(spec)
    assert r.certify()["ok"]
    assert set(r.write(tmp_path)) == {"controller.json", "controller.qsct", "controller.h", "report.json", "report.html"}
    for path in ("controller.json", "controller.qsct"):
        c = qsc.load_controller(tmp_path / path)
        assert c.memory == 1
        rng = random.Random(5)
        for x0 in initial_states(ref, 200, rng):
            k0 = ref.cell(x0)
            if c.lookup_cell([k0]) < 0:
                continue
            steps = int(r.steps[k0 - r.lower[0]])
            seen = run_exact(ref, lambda k: None if c.lookup_cell([k]) < 0 else c.alphabet[c.lookup_cell([k])], x0,
                             steps + 10, rng)
            check_run(ref, seen, steps)


def test_memory_controller_steps_through_its_windows_in_exact_closed_loops():
    spec = json.loads((SPECS / "memory_scalar.json").read_text())
    ref = Scalar(spec)
    assert not qsc.synthesize(spec, memory=1).realizable  # the memory is needed
    r = qsc.synthesize(spec)
    assert r.memory == 2 and r.realizable
    assert r.certify()["ok"] and r.certified
    c = r.controller()
    assert c.memory == 2
    with pytest.raises(TypeError):
        c.lookup([0.0])
    rng = random.Random(11)
    runs = 0
    for x0 in initial_states(ref, 300, rng):
        k0 = ref.cell(x0)
        c.reset()
        steps = int(r.steps[k0 - r.lower[0]])
        assert steps >= 0 and c.lookup_cell([k0]) == r.inputs[k0 - r.lower[0]]
        returned = []
        seen = run_exact(ref, lambda k: returned.append(c.step([k])) or returned[-1], x0, steps + 10, rng)
        check_run(ref, seen, steps)
        node = c.node
        assert node["cells"][-1] == [ref.cell(seen[-1])] and len(node["cells"]) <= 2
        # what this run observed: the last two cells it gave step(), the input returned between them
        observed = c.observed
        assert observed["cells"] == [[ref.cell(x)] for x in seen[-2:]]
        assert len(observed["inputs"]) == 1
        index, between = observed["inputs"][0], returned[-2]
        assert (between is qsc.ANY_INPUT) if index == -2 else list(c.alphabet[index]) == list(between)
        runs += 1
    c.reset()
    assert c.observed is None
    assert runs > 100


def test_two_dimensional_arrays_match_the_command_line_files(tmp_path):
    r = qsc.synthesize(SPECS / "double_integrator.json")
    assert r.certify()["ok"]
    r.write(tmp_path / "py")
    cli = tmp_path / "cli"
    subprocess.run([os.environ["QSC_SYNTH"], "synth", str(SPECS / "double_integrator.json"), "-o", str(cli)],
                   check=True, capture_output=True)
    for name in ("controller.json", "controller.qsct", "controller.h"):
        assert (tmp_path / "py" / name).read_bytes() == (cli / name).read_bytes(), name
    table = json.loads((cli / "controller.json").read_text())
    entries = {tuple(e["cell"]): e for e in table["cells"]}
    assert r.inputs.shape == r.shape and r.steps.shape == r.shape and r.basin.dtype == bool
    for index in np.ndindex(*r.shape):
        cell = tuple(int(l + i) for l, i in zip(r.lower, index))
        e = entries.get(cell)
        assert r.inputs[index] == (e["input"] if e else -1)
        assert r.steps[index] == (e["steps"] if e and e["steps"] is not None else -1)
    report = json.loads((cli / "report.json").read_text())
    assert int(r.basin.sum()) == len(entries)
    assert r.realizable == report["practical_stability"]["holds"] and report["basin"]["cells"] == len(entries)


def test_lookup_is_exact_on_the_faces_of_a_non_dyadic_grid():
    spec = SCALARS["negative_disturbed"]  # cells of 1/3, offset 1/6
    ref = Scalar(spec)
    c = qsc.synthesize(spec).controller()
    for k in ref.k_cells:
        face = ref.face(k)
        below, above = math.nextafter(float(face), -math.inf), math.nextafter(float(face), math.inf)
        for x in (float(face), below, above):
            assert c.cell([x]) == [ref.cell(Fraction(x))], (k, x)
            i = c.lookup_cell(c.cell([x]))
            u = c.lookup([x])
            assert (u is None) == (i < 0) and (u is None or u[0] == c.alphabet[i][0])


def test_simulate_finds_no_violation_of_a_certified_table():
    r = qsc.synthesize(SPECS / "double_integrator.json")
    assert r.certify()["ok"]
    s = qsc.simulate(SPECS / "double_integrator.json", r.controller(), trials=300, seed=3)
    assert s["trials"] == 300 and s["violations"] == 0 and s["first_violation"] is None
    assert s["max_steps_seen"] <= s["certified_max_steps"]
    states = s["trajectories"][0]["states"]
    assert states.shape[1] == 2 and np.all(np.abs(states) <= 1.025)


def test_errors_carry_their_json_path(tmp_path):
    spec = dict(SCALARS["unstable"])
    with pytest.raises(qsc.SpecError) as e:
        qsc.read_spec({**spec, "colour": "red"})
    assert e.value.json_path == "$.colour" and "unknown key" in str(e.value)
    with pytest.raises(qsc.SpecError) as e:
        qsc.read_spec({**spec, "system": {"A": [[1, 2]], "B": [[1]]}})
    assert e.value.json_path == "$.system.A" and isinstance(e.value, ValueError)
    with pytest.raises(qsc.SpecError) as e:
        qsc.read_spec(SPECS / "broken" / "ragged_A.json")
    assert e.value.json_path == "$.system.A[1]"
    with pytest.raises(OSError):
        qsc.read_spec(SPECS / "no_such_spec.json")
    with pytest.raises(qsc.TableError) as e:
        qsc.load_controller(SOURCE / "tests" / "data" / "errors" / "table_input_out_of_range.json")
    assert e.value.json_path == "$.cells[0].input"
    spec_from_file = qsc.read_spec(SPECS / "scalar_unstable.json")
    assert spec_from_file.n == 1 and spec_from_file.alphabet.shape == (17, 1) and spec_from_file.K[1][0] == 2.125


def test_the_example_script_draws_the_basin(tmp_path):
    out = tmp_path / "basin.png"
    subprocess.run([sys.executable, str(SOURCE / "examples" / "python_basin" / "basin.py"),
                    str(SPECS / "double_integrator.json"), str(out)], check=True, capture_output=True)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10000


def test_certify_says_none_for_what_did_not_fail():
    certified = qsc.synthesize(SPECS / "canon_unstable.json").certify()
    assert certified["ok"] and certified["j_covered"]
    assert certified["failure"] is None and certified["failing_cell"] is None
    # memory_scalar at memory 1: a sound table (of no cell) that leaves J uncovered, which it says
    uncovered = qsc.synthesize(SPECS / "memory_scalar.json", memory=1).certify()
    assert uncovered["ok"] and not uncovered["j_covered"]
    assert isinstance(uncovered["failure"], str) and "J cell" in uncovered["failure"]


def test_read_spec_takes_numpy_arrays_as_the_lists_they_hold(tmp_path):
    import json
    import numpy as np
    text = json.loads((SPECS / "double_integrator.json").read_text())
    system = dict(text["system"], A=np.array(text["system"]["A"], dtype=np.float64), B=np.array(text["system"]["B"]))
    sets = dict(text["sets"], K={"hypercube": np.float64(text["sets"]["K"]["hypercube"])})
    from_arrays = qsc.synthesize(dict(text, system=system, sets=sets))
    from_lists = qsc.synthesize(text)
    assert from_arrays.verdict == from_lists.verdict
    from_arrays.write(tmp_path / "arrays")
    from_lists.write(tmp_path / "lists")
    assert (tmp_path / "arrays" / "controller.json").read_bytes() == (tmp_path / "lists" / "controller.json").read_bytes()
    with pytest.raises(TypeError, match="object is not a number, list or dict"):
        qsc.read_spec(dict(text, name=object()))


def test_simulate_takes_a_controller_path_as_it_takes_a_spec_path(tmp_path):
    spec = SPECS / "canon_unstable.json"
    r = qsc.synthesize(spec)
    r.write(tmp_path)
    by_object = qsc.simulate(spec, r.controller(), trials=300)
    for table in ("controller.json", "controller.qsct"):
        by_path = qsc.simulate(spec, tmp_path / table, trials=300)
        assert by_path["trials"] == by_object["trials"] == 300 and by_path["violations"] == by_object["violations"] == 0
        assert by_path["max_steps_seen"] == by_object["max_steps_seen"]
        assert [t["states"].tolist() for t in by_path["trajectories"]] == [t["states"].tolist() for t in by_object["trajectories"]]


def test_reprs_say_what_an_object_is_and_signatures_name_python_types():
    spec = qsc.read_spec(SPECS / "canon_unstable.json")
    assert repr(spec) == f"qsc.Spec('canon_unstable', n=2, m=1, {len(spec.alphabet)} inputs, practical_stability, memory 1)"
    r = qsc.synthesize(spec)
    basin = int((r.inputs != -1).sum())
    assert repr(r) == f"qsc.Result('canon_unstable', memory 1: realizable, basin of {basin} cells, certified: not yet)"
    r.certify()
    assert repr(r).endswith("certified: yes)")
    assert repr(r.controller()) == f"qsc.Controller('canon_unstable', memoryless, {basin} cells)"
    m = qsc.synthesize(SPECS / "memory_scalar.json")
    assert repr(m.controller()).startswith("qsc.Controller('memory_scalar', memory 2, ")
    assert "-> qsc.Controller" in qsc.Result.controller.__doc__ and "anonymous" not in qsc.load_controller.__doc__


def test_edges_exact_are_the_faces_the_doubles_round():
    r = qsc.synthesize(SPECS / "double_integrator.json")
    step, lower = Fraction(1, 20), Fraction(-41, 40)  # the spec's 0.05 and the face below -1.025 + 0.025 = -1
    for axis in range(2):
        exact = r.edges_exact[axis]
        assert len(exact) == r.shape[axis] + 1 == len(r.edges[axis])
        assert exact[0] == lower and all(b - a == step for a, b in zip(exact, exact[1:]))
        assert [float(e) for e in exact] == list(r.edges[axis])


def test_cell_and_lookup_take_arrays_of_states_row_by_row():
    c = qsc.synthesize(SPECS / "double_integrator.json").controller()
    rng = np.random.default_rng(5)
    states = rng.uniform(-1.2, 1.2, size=(400, 2))  # some outside K, so outside the table
    cells = c.cell(states)
    assert cells.shape == (400, 2) and cells.dtype == np.int64
    assert all(list(cells[i]) == c.cell(list(states[i])) for i in range(400))
    indices = c.lookup_cell(cells)
    assert indices.shape == (400,) and all(indices[i] == c.lookup_cell(list(cells[i])) for i in range(400))
    inputs = c.lookup(states)
    assert inputs.shape == (400, 1)
    outside = 0
    for i in range(400):
        one = c.lookup(list(states[i]))
        if one is None:
            outside += 1
            assert np.isnan(inputs[i]).all()
        else:
            assert list(inputs[i]) == list(one)
    assert 0 < outside < 400
    with pytest.raises(ValueError, match=r"\(N, 2\) array"):
        c.cell(np.zeros((3, 3)))


def test_max_memory_bounds_a_synthesis_as_the_command_does():
    # pendulum at memory 2 needs far more than 64 MiB (qsc-synth refuses it with exit 65 as well)
    with pytest.raises(qsc.BudgetExceeded, match=r"more than the memory budget of") as refused:
        qsc.synthesize(SPECS / "sampled" / "pendulum.json", memory=2, max_memory="64M")
    assert refused.value.json_path == "$.synthesis.memory"
    assert qsc.synthesize(SPECS / "memory_scalar.json", max_memory=64 * 2**20).realizable  # within it
    with pytest.raises(ValueError, match="max_memory lots"):
        qsc.synthesize(SPECS / "memory_scalar.json", max_memory="lots")


# At memory 2 these run for seconds: pendulum 6 s to its table and 4 s more to certify it, two_input
# 22 s to its table (on 2 cores).
LONG_SYNTHESIS = SPECS / "sampled" / "pendulum.json"
LONGER_SYNTHESIS = SPECS / "sampled" / "two_input.json"


def test_a_timeout_stops_a_synthesis_and_its_certificate_with_timeout_error():
    started = time.monotonic()
    with pytest.raises(TimeoutError, match=r"synthesize: stopped: the time limit \(timeout=0.3 s\) was reached"):
        qsc.synthesize(LONGER_SYNTHESIS, memory=2, timeout=0.3)
    assert time.monotonic() - started < 5  # stopped, not run to its end
    r = qsc.synthesize(SPECS / "memory_scalar.json", timeout=120)  # within it: as without one
    assert r.realizable
    with pytest.raises(ValueError, match="timeout 0: expected a positive number of seconds"):
        qsc.synthesize(SPECS / "memory_scalar.json", timeout=0)
    with pytest.raises(ValueError, match="timeout -1: expected a positive number of seconds"):
        r.certify(timeout=-1)
    assert r.certify(timeout=120)["ok"] and r.certified


def test_a_certificate_stopped_by_its_timeout_leaves_the_result_uncertified():
    r = qsc.synthesize(LONG_SYNTHESIS, memory=2)
    with pytest.raises(TimeoutError, match=r"certify: stopped: the time limit \(timeout=0.2 s\)"):
        r.certify(timeout=0.2)
    assert r.certified is None


def test_ctrl_c_interrupts_a_synthesis_with_keyboard_interrupt():
    # In a child, so that the signal meets the synthesis and nothing else of this session.
    script = (
        "import sys, time, qsc\n"
        "print('started', flush=True)\n"
        "t = time.monotonic()\n"
        "try:\n"
        f"    qsc.synthesize({str(LONGER_SYNTHESIS)!r}, memory=2)\n"
        "    print('finished')\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted after', time.monotonic() - t)\n")
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert child.stdout.readline() == "started\n"
    time.sleep(0.5)
    child.send_signal(signal.SIGINT)
    out, _ = child.communicate(timeout=60)
    assert child.returncode == 0
    assert out.startswith("interrupted after ")
    assert float(out.split()[-1]) < 5  # at once, not after the 22 s the synthesis takes
