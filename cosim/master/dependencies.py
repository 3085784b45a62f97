"""Direct dependencies per variable (FMI 2.0 ModelStructure) and the orders that follow from them.

Nodes are variables (component index, variable name). A connection is an edge source output -> target input; an
output with direct feedthrough adds input -> output inside a component. An output whose `dependencies` are not
declared depends on every input (FMI 2.0), and so does an output missing from <Outputs>. Only a cycle between
variables is an algebraic loop; a cycle between components whose variables do not close a loop is not.
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass


@dataclass(frozen=True)
class Wire:
    """One connection: component `target`'s input `input` is fed by component `source`'s output `output`."""

    source: int
    output: str
    target: int
    input: str
    label: str  # "a.y -> b.u", for messages


def feedthrough(md, initialization: bool) -> dict[str, set[str]]:
    """Output name -> the inputs it depends on directly, at communication points or (initialization=True) in
    initialization mode, from a fmpy model description."""
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    declared = {u.variable.name: u.dependencies for u in md.outputs}
    if initialization and md.initialUnknowns:  # an output not among the initial unknowns is exact: no dependency
        listed = {u.variable.name: u.dependencies for u in md.initialUnknowns}
        declared = {name: listed.get(name, []) for name in outputs}
    every = frozenset(inputs)  # one set shared by the outputs that declare nothing: memory linear, not outputs x inputs
    return {name: every if declared.get(name) is None else {d.name for d in declared[name] if d.name in inputs}
            for name in outputs}


def direct_inputs(feed: dict[str, set[str]]) -> set[str]:
    """Inputs that some output depends on directly (a set shared by several outputs is counted once)."""
    return set().union(*distinct_sets(feed).values()) if feed else set()


def distinct_sets(feed: dict[str, set[str]]) -> dict[int, set[str]]:
    """The input sets of `feed` by identity, each once (feedthrough shares one for the outputs that declare nothing)."""
    return {id(ins): ins for ins in feed.values()}


def strongly_connected(nodes: list, edges: dict) -> list[list]:
    """Tarjan's strongly connected components of a directed graph (iterative), in reverse topological order."""
    index, low, on_stack, stack, result, counter = {}, {}, set(), [], [], [0]
    for root in nodes:
        if root in index:
            continue
        work = [(root, iter(edges.get(root, ())))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, successors = work[-1]
            advanced = False
            for nxt in successors:
                if nxt not in index:
                    index[nxt] = low[nxt] = counter[0]
                    counter[0] += 1
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(edges.get(nxt, ()))))
                    advanced = True
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                members = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    members.append(member)
                    if member == node:
                        break
                result.append(members)
    return result


def variable_cycles(wires: list[Wire], feeds: list[dict[str, set[str]]]) -> list[list[tuple]]:
    """Sets of variables (component, name) that depend on each other through connections and direct feedthrough:
    the algebraic loops."""
    edges: dict[tuple, list] = {}
    for w in wires:
        edges.setdefault((w.source, w.output), []).append((w.target, w.input))
    for c, feed in enumerate(feeds):
        sharing: dict[int, list[str]] = {}
        for out, ins in feed.items():
            sharing.setdefault(id(ins), []).append(out)
        for out, ins in feed.items():
            if len(sharing[id(ins)]) > 1 and len(ins) > 1:  # many outputs on one input set: edges through a hub
                continue
            for i in ins:
                edges.setdefault((c, i), []).append((c, out))
        for key, ins in distinct_sets(feed).items():  # inputs -> hub -> outputs: |ins| + |outs| edges, not the product
            outs = sharing[key]
            if len(outs) > 1 and len(ins) > 1:
                hub = (c, Hub(key))
                for i in ins:
                    edges.setdefault((c, i), []).append(hub)
                edges[hub] = [(c, out) for out in outs]
    nodes = sorted(set(edges) | {n for targets in edges.values() for n in targets}, key=str)
    sccs = [[n for n in scc if not isinstance(n[1], Hub)] for scc in strongly_connected(nodes, edges)]
    return [sorted(scc, key=str) for scc in sccs if len(scc) > 1 or (scc and scc[0] in edges.get(scc[0], ()))]


@dataclass(frozen=True)
class Hub:
    """A node standing for one input set that several outputs share (never in a result: it only carries edges)."""

    key: int


def component_groups(n: int, wires: list[Wire], feeds: list[dict[str, set[str]]]) -> list[list[int]]:
    """Components in strongly connected groups, the groups in dependency order (a component comes after the
    sources of the inputs its outputs depend on), declaration order within a group and between independent ones."""
    needs: dict[int, set[int]] = {c: set() for c in range(n)}
    direct = [direct_inputs(feed) for feed in feeds]  # once per component: linear in wires + dependencies
    for w in wires:
        if w.input in direct[w.target]:
            needs[w.target].add(w.source)
    edges = {c: sorted(needs[c]) for c in range(n)}  # c -> the components it must come after
    groups = [sorted(g) for g in strongly_connected(list(range(n)), edges)]  # sources before their targets
    group_of = {c: gi for gi, g in enumerate(groups) for c in g}
    # Kahn over the condensation, the lowest component index first, so independent groups keep declaration order;
    # a heap of the ready groups and a count of each group's unfinished predecessors (linear, not groups^2)
    after = {gi: {group_of[s] for c in g for s in needs[c]} - {gi} for gi, g in enumerate(groups)}
    waiting = {gi: len(before) for gi, before in after.items()}
    followers: dict[int, list[int]] = {}
    for gi, before in after.items():
        for b in before:
            followers.setdefault(b, []).append(gi)
    ready = [(groups[gi][0], gi) for gi in range(len(groups)) if not waiting[gi]]
    heapq.heapify(ready)
    ordered = []
    while ready:
        _, gi = heapq.heappop(ready)
        ordered.append(groups[gi])
        for f in followers.get(gi, ()):
            waiting[f] -= 1
            if not waiting[f]:
                heapq.heappush(ready, (groups[f][0], f))
    return ordered


def settle_pulls(order: list[int], wires: list[Wire], feeds: list[dict[str, set[str]]],
                 lagging: set[Wire]) -> list[int]:
    """Components whose inputs must be set again after a Gauss-Seidel macro step (in `order`) so that every
    output at the new communication point holds its value for the inputs at that point: needed when components
    form a cycle but their variables do not. `lagging` wires (on a broken algebraic loop) are left at the older
    value. Empty for systems whose component order satisfies every direct feedthrough."""
    into: dict[int, list[Wire]] = {}
    for w in wires:
        into.setdefault(w.target, []).append(w)
    direct = {c: direct_inputs(feeds[c]) for c in into}  # once per component, not once per pull
    stepped: set[int] = set()
    final_out: dict[tuple, bool] = {}
    final_in: dict[Wire, bool] = {}

    def pull(c: int) -> None:
        wired = into.get(c, ())
        for w in wired:
            final_in[w] = (w.input not in direct[c] or w in lagging
                           or (w.source in stepped and final_out.get((w.source, w.output), True)))
        # an output is final unless it depends on a wired input that is not: one set per pull, then each output
        # meets it in min(its inputs, stale inputs) lookups (linear, not outputs x wires)
        stale_inputs = {w.input for w in wired if not final_in[w]}
        for out, ins in feeds[c].items():  # outputs follow the inputs they depend on, before and after the step
            final_out[(c, out)] = stale_inputs.isdisjoint(ins)

    for c in order:
        pull(c)
        stepped.add(c)
    pulls: list[int] = []
    for _ in range(len(wires) + 1):
        stale = [c for c in order if any(not final_in[w] for w in into.get(c, ()))]
        if not stale:
            return pulls
        ready = [c for c in stale if all(final_out.get((w.source, w.output), True)
                                         for w in into[c] if not final_in[w])]
        c = ready[0] if ready else stale[0]
        pull(c)
        pulls.append(c)
    return pulls
