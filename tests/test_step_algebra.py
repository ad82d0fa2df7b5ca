"""The step algebra is written once (`driveby.solver._steps`) and every kernel composes it.

Five expressions of a Newmark step of the coupled system (docs/theory.md, the solver's
algebra): the coupling row P_j = kappa_j N_j + c_j v N'_j, the contact's load on its
vehicle, the tyre dashpot's history, S = I + P Y (I - D) and the contact forces
f = h - (I - D) g. Each is one helper of ``_steps``; the four kernels (banded single run,
batch, modal, passes) reach each of them, directly or through another helper, and no
solver module outside ``_steps`` writes the P-row's or (I - D)'s arithmetic itself. An
AST walk: names and numbers do not matter to the shapes compared, so a copy with other
variable names is found too.
"""

import ast
from pathlib import Path

SOLVER = Path(__file__).resolve().parents[1] / "src" / "driveby" / "solver"
KERNELS = ("_kernel", "_batch_kernel", "_modal_kernel", "_passes_kernel")
#: expression -> its helper in _steps
ALGEBRA = {
    "P row": "p_coefficient",
    "vehicle-side load": "vehicle_side_load",
    "damper history": "damper_history",
    "S = I + P Y (I - D)": "coupling_entry",
    "f = h - (I - D) g": "contact_force",
}


def _tree(name):
    return ast.parse((SOLVER / f"{name}.py").read_text())


def _calls(node):
    """The names called anywhere under ``node``."""
    return {c.func.id for c in ast.walk(node)
            if isinstance(c, ast.Call) and isinstance(c.func, ast.Name)}


def _steps_graph():
    return {f.name: _calls(f) for f in _tree("_steps").body if isinstance(f, ast.FunctionDef)}


def _reached(names, graph):
    seen, todo = set(), list(names)
    while todo:
        n = todo.pop()
        if n in seen:
            continue
        seen.add(n)
        todo.extend(graph.get(n, ()))
    return seen


def _shape(node) -> str:
    """An expression with every name, attribute, subscript and number abstracted."""
    if isinstance(node, ast.BinOp):
        return f"({_shape(node.left)}{type(node.op).__name__}{_shape(node.right)})"
    if isinstance(node, ast.IfExp):
        return f"({_shape(node.body)} if {_shape(node.test)} else {_shape(node.orelse)})"
    if isinstance(node, ast.Compare):
        return "cmp"
    if isinstance(node, ast.Constant):
        return "c"
    if isinstance(node, ast.Call):
        return "call"
    return "v"


def _returned(graph_tree, name):
    fn = next(f for f in graph_tree.body if isinstance(f, ast.FunctionDef) and f.name == name)
    return next(n.value for n in ast.walk(fn) if isinstance(n, ast.Return))


def test_each_expression_is_one_helper_defined_once():
    defined = {}
    for path in SOLVER.glob("*.py"):
        for f in ast.walk(ast.parse(path.read_text())):
            if isinstance(f, ast.FunctionDef) and f.name in ALGEBRA.values():
                defined.setdefault(f.name, []).append(path.stem)
    assert defined == {h: ["_steps"] for h in ALGEBRA.values()}


def test_every_kernel_composes_the_algebra():
    graph = _steps_graph()
    for kernel in KERNELS:
        reached = _reached(_calls(_tree(kernel)), graph)
        missing = {what for what, helper in ALGEBRA.items() if helper not in reached}
        # a kernel that writes one of them itself no longer calls its helper
        assert not missing, (kernel, missing)


def test_no_solver_module_writes_the_p_row_or_i_minus_d_itself():
    steps = _tree("_steps")
    shapes = {_shape(_returned(steps, "p_coefficient")): "P row (kappa w + c v w')",
              _shape(_returned(steps, "released")): "(I - D)_kl"}
    # the shapes are specific: a sum of a product and a triple product, a Kronecker delta
    # minus a value (a mistake here would make the test vacuous)
    assert set(shapes) == {"((vMultv)Add((vMultv)Multv))", "((c if cmp else c)Subv)"}
    found = []
    for path in SOLVER.glob("*.py"):
        tree = ast.parse(path.read_text())
        for fn in ast.walk(tree):
            if not isinstance(fn, ast.FunctionDef):
                continue
            if path.stem == "_steps" and fn.name in {"p_coefficient", "released", "road_load"}:
                continue  # the helpers themselves (road_load: k r + c v r', the same law)
            for node in ast.walk(fn):
                if isinstance(node, ast.expr) and _shape(node) in shapes:
                    found.append(f"{path.name}:{node.lineno} {shapes[_shape(node)]}")
    assert not found, found


def test_the_shape_finder_finds_a_renamed_copy():
    # the finder sees a P row written with other names, so the test above can fail
    copy = ast.parse("g = kap[j, r] * gw[j, r] + cj * vel[r] * gs[j, r]").body[0].value
    assert _shape(copy) == "((vMultv)Add((vMultv)Multv))"
