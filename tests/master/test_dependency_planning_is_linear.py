"""Planning the orders (dependency groups, algebraic loops, settle pulls, broken connections) costs time linear in
the connections and declared dependencies, not connections x outputs: two components with N inputs and N outputs
wired 1:1 plan at N = 20000 in less than 40 times the CPU time of N = 2000 (linear: 10, measured 14-18 with
cache effects; quadratic: 100, the old code measured 127)."""
import gc
import time
import warnings

from cosim.master.coupling import Coupling
from cosim.master.dependencies import Wire, component_groups, settle_pulls, variable_cycles


class Declared:
    """A stand-in component: a name and the direct dependencies of its outputs (what an FMU's ModelStructure says)."""

    def __init__(self, name: str, feed: dict):
        self.name, self.feed = name, feed

    def direct_dependencies(self, initialization: bool) -> dict:
        return self.feed


def wires(n: int, ring: bool) -> list[Wire]:
    """a.y_i -> b.u_i; ring: also b.y_i -> a.u_i."""
    out = [Wire(0, f"y{i}", 1, f"u{i}", f"a.y{i} -> b.u{i}") for i in range(n)]
    if ring:
        out += [Wire(1, f"y{i}", 0, f"u{i}", f"b.y{i} -> a.u{i}") for i in range(n)]
    return out


def feed(n: int, kind: str) -> dict:
    """Output -> inputs: 'none' (dependencies=""), 'diagonal' (y_i on u_i), 'every' (undeclared: one shared set)."""
    if kind == "none":
        return {f"y{i}": set() for i in range(n)}
    if kind == "diagonal":
        return {f"y{i}": {f"u{i}"} for i in range(n)}
    every = frozenset(f"u{i}" for i in range(n))
    return {f"y{i}": every for i in range(n)}


def unplanned(n: int, kind: str, ring: bool) -> Coupling:
    coupling = Coupling.__new__(Coupling)  # the real planning on stand-in components (no FMU needs loading)
    coupling.slaves = [Declared("a", feed(n, kind)), Declared("b", feed(n, kind))]
    coupling.wires, coupling.algorithm = wires(n, ring), "gauss-seidel"
    return coupling


def plan(coupling: Coupling) -> Coupling:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        coupling._plan_orders()
    return coupling


def planned(n: int, kind: str, ring: bool) -> Coupling:
    return plan(unplanned(n, kind, ring))


def cpu_seconds(n: int, kind: str, ring: bool, repeat: int) -> float:
    """The least CPU time (s) of planning, the garbage collector off (its passes grow with the heap, not the plan)."""
    best = float("inf")
    for _ in range(repeat):
        coupling = unplanned(n, kind, ring)
        gc.disable()
        try:
            start = time.process_time()
            plan(coupling)
            best = min(best, time.process_time() - start)
        finally:
            gc.enable()
    return best


def test_planning_is_not_quadratic_in_the_connections():
    for kind, ring in (("none", False), ("diagonal", True), ("every", False), ("every", True)):
        small, large = cpu_seconds(2000, kind, ring, 5), cpu_seconds(20000, kind, ring, 2)
        assert large < 40 * max(small, 1e-3), (kind, ring, small, large)


def chain_of_components(n: int) -> list[list[int]]:
    """n components, each y on its u, wired c_{k+1}.y -> c_k.u (declared backwards): the order is n-1, ..., 0."""
    links = [Wire(k + 1, "y", k, "u", f"c{k + 1}.y -> c{k}.u") for k in range(n - 1)]
    return component_groups(n, links, [{"y": {"u"}}] * n)


def test_ordering_many_components_is_not_quadratic():
    def seconds(n: int, repeat: int) -> float:
        best = float("inf")
        for _ in range(repeat):
            gc.disable()
            try:
                start = time.process_time()
                chain_of_components(n)
                best = min(best, time.process_time() - start)
            finally:
                gc.enable()
        return best

    assert chain_of_components(5) == [[4], [3], [2], [1], [0]]
    small, large = seconds(2000, 5), seconds(20000, 2)
    assert large < 40 * max(small, 1e-3), (small, large)


def test_the_orders_follow_the_closed_forms():
    """One way without feedthrough: a then b, no loop. Diagonal ring: n loops {a.u_i, a.y_i, b.u_i, b.y_i}, each
    broken at b.y_i -> a.u_i. Undeclared ring: one loop of all 4n variables, broken at every b.y_i -> a.u_i."""
    n = 50
    one_way = planned(n, "none", False)
    assert one_way.step_order == [0, 1] and one_way.broken == [] and one_way.settle == []
    diagonal = planned(n, "diagonal", True)
    assert [w.label for w in diagonal.broken] == [f"b.y{i} -> a.u{i}" for i in range(n)]
    loops = variable_cycles(wires(n, True), [feed(n, "diagonal")] * 2)
    assert sorted(map(sorted, loops)) == sorted(sorted([(0, f"u{i}"), (0, f"y{i}"), (1, f"u{i}"), (1, f"y{i}")])
                                                for i in range(n))
    every = planned(n, "every", True)
    assert [w.label for w in every.broken] == [f"b.y{i} -> a.u{i}" for i in range(n)]
    (loop,) = variable_cycles(wires(n, True), [feed(n, "every")] * 2)
    assert sorted(loop) == sorted((c, f"{v}{i}") for c in (0, 1) for v in "uy" for i in range(n))


def test_a_shared_input_set_closes_a_loop_only_through_its_own_inputs():
    """Must fail if the shared set's hub joined unrelated variables: a.y0, a.y1 share {a.u0}; a.y2 has {a.u1}.
    a.y0 -> a.u1 closes a.u1 -> a.y2 -> ... only if a.y2 feeds a.u0: it does not, so no loop; wiring a.y2 -> a.u0
    makes one loop {a.u0, a.y0, a.u1, a.y2} (a.y1 depends on it but is not on it)."""
    shared = frozenset({"u0"})
    feeds = [{"y0": shared, "y1": shared, "y2": {"u1"}}]
    open_chain = [Wire(0, "y0", 0, "u1", "a.y0 -> a.u1")]
    assert variable_cycles(open_chain, feeds) == []
    closed = open_chain + [Wire(0, "y2", 0, "u0", "a.y2 -> a.u0")]
    assert variable_cycles(closed, feeds) == [sorted([(0, "u0"), (0, "y0"), (0, "u1"), (0, "y2")], key=str)]
    # two shared outputs on two shared inputs: the hub path (more than one input) gives the same loop as the sets
    # written out one by one
    both = frozenset({"u0", "u1"})
    hub_loops = variable_cycles(closed, [{"y0": both, "y1": both, "y2": {"u1"}}])
    copies = variable_cycles(closed, [{"y0": {"u0", "u1"}, "y1": {"u0", "u1"}, "y2": {"u1"}}])
    assert hub_loops == copies == [sorted([(0, "u0"), (0, "y0"), (0, "u1"), (0, "y2")], key=str)]


def test_settle_pulls_and_groups_see_each_wired_feedthrough_input():
    """b's y depends on u (fed by a); a's y depends on nothing: a before b, nothing to pull again. Reversed
    dependency (a.y on a.u, fed by b.y, b.y on nothing): b before a."""
    w = [Wire(0, "y", 1, "u", "a.y -> b.u"), Wire(1, "y", 0, "u", "b.y -> a.u")]
    assert component_groups(2, w, [{"y": set()}, {"y": {"u"}}]) == [[0], [1]]
    assert component_groups(2, w, [{"y": {"u"}}, {"y": set()}]) == [[1], [0]]
    assert settle_pulls([0, 1], w, [{"y": set()}, {"y": {"u"}}], set()) == []
